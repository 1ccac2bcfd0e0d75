"""cad_model.py -- a CAD-like test part, triangulated: a box with a cylindrical boss on its top
face whose upper rim is chamfered. Closed, consistently oriented (outward normals), every face
shared by exactly two triangles. Its sharp edges: the box's 12 edges (90 degrees), the boss's
foot circle (90), and the chamfer's two circles (45 each); its corners: the box's 8 vertices.

cad_part(k) -> (V [nv, 3] float64, F [nt, 3] int32); k (a multiple of 8) points on every ring."""

import numpy as np


def _square_ring(k, half):
    """k points on the boundary of the square [-half, half]^2, counter-clockwise from angle 0,
    where the rays at angles 2 pi j / k meet it (k multiple of 8: the corners are on the ring)."""
    a = 2 * np.pi * np.arange(k) / k
    c, s = np.cos(a), np.sin(a)
    r = half / np.maximum(np.abs(c), np.abs(s))
    return np.stack([r * c, r * s], 1)


def _circle_ring(k, radius):
    a = 2 * np.pi * np.arange(k) / k
    return radius * np.stack([np.cos(a), np.sin(a)], 1)


def _band(rings, k, F):
    """Quads between consecutive rings (lists of vertex index arrays), split into triangles; the
    rings run counter-clockwise seen from +z, and each band's outward side follows from the order."""
    for lo, hi in zip(rings[:-1], rings[1:]):
        for j in range(k):
            a, b, c, d = lo[j], lo[(j + 1) % k], hi[(j + 1) % k], hi[j]
            F += [(a, b, c), (a, c, d)]


def cad_part(k=64, half=1.0, height=0.6, radius=0.45, boss=0.4, chamfer=0.1, rows=6):
    assert k % 8 == 0
    V = []

    def ring(xy, z):
        start = len(V)
        V.extend((x, y, z) for x, y in xy)
        return np.arange(start, start + len(xy))

    square = _square_ring(k, half)
    circle = _circle_ring(k, radius)
    F = []
    # Bottom face, from the centre outwards (seen from below: clockwise from +z, outward = -z).
    centre = len(V)
    V.append((0.0, 0.0, 0.0))
    bottom = [ring(square * t, 0.0) for t in np.linspace(1 / rows, 1, rows)]
    for j in range(k):
        F.append((centre, bottom[0][(j + 1) % k], bottom[0][j]))
    _band(bottom[::-1], k, F)
    F[-k * 2 * (rows - 1):] = [(a, c, b) for a, b, c in F[-k * 2 * (rows - 1):]]
    # Box sides, bottom to top.
    sides = [bottom[-1]] + [ring(square, z) for z in np.linspace(0, height, rows + 1)[1:]]
    _band(sides, k, F)
    # Top face: the square ring inwards to the boss's foot circle (outward = +z).
    top = [sides[-1]] + [ring((1 - t) * square + t * circle, height) for t in np.linspace(0, 1, rows + 1)[1:]]
    _band(top[::-1], k, F)
    n_top = k * 2 * rows
    F[-n_top:] = [(a, c, b) for a, b, c in F[-n_top:]]
    # Boss wall up to the chamfer, the chamfer, and the cap (outward = +z) towards its centre.
    wall = [top[-1]] + [ring(circle, z) for z in np.linspace(height, height + boss - chamfer, rows + 1)[1:]]
    _band(wall, k, F)
    rim = ring(circle * ((radius - chamfer) / radius), height + boss)
    _band([wall[-1], rim], k, F)
    cap = [rim] + [ring(circle * ((radius - chamfer) / radius) * t, height + boss)
                   for t in np.linspace(1, 0, rows + 1)[1:-1]]
    _band(cap, k, F)
    apex = len(V)
    V.append((0.0, 0.0, height + boss))
    for j in range(k):
        F.append((cap[-1][j], cap[-1][(j + 1) % k], apex))
    return np.array(V, np.float64), np.array(F, np.int32)
