# SPDX-License-Identifier: GPL-2.0-or-later
"""The frame whose (u, v) plane the tiles cut (no Dask, no bpy).

A height field is cut in the world's xy plane. A general mesh (a closed model, a wall, anything
folding over in z) is cut in a frame fitted to it: its origin the surface's centre of mass, its
axes the principal axes of the surface's mass (the eigenvectors of its second moment about the
centre), u and v the two of largest extent, w = u x v. The runner works on the surface moved into
that frame (a rigid motion: cells, masses and power distances are those of the user's surface up
to rounding), and the samples are put back on the user's triangles by their faces and barycentric
coordinates at the end.

Nothing here decides a result's correctness: a frame only shapes the tiles, and every cell of the
merged result is certified in its check window (runner.py) whatever the frame.
"""

import numpy as np

FRAMES = ("auto", "xy", "principal")


class Frame:
    """origin [3] and axes [3, 3] (rows u, v, w: orthonormal, right-handed); name "xy" (the
    identity: points are used as they are) or "principal"."""

    def __init__(self, name, origin, axes):
        self.name = name
        self.origin = np.asarray(origin, dtype=np.float64)
        self.axes = np.asarray(axes, dtype=np.float64)

    @property
    def identity(self):
        return self.name == "xy"

    def to_frame(self, points):
        """World points [n, 3] in frame coordinates (u, v, w)."""
        points = np.asarray(points, dtype=np.float64)
        return points if self.identity else (points - self.origin) @ self.axes.T

    def vector_to_world(self, vectors):
        """Frame vectors [n, 3] (normals) in world coordinates."""
        vectors = np.asarray(vectors, dtype=np.float64)
        return vectors if self.identity else vectors @ self.axes


def xy_frame():
    return Frame("xy", np.zeros(3), np.eye(3))


def _triangle_masses(vertices, triangles, density):
    """Area x mean density of every triangle [m]."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    if density is None:
        return area
    return area * density[triangles].mean(axis=1)


def is_height_field(vertices, triangles):
    """True when every triangle of positive area faces the same way along z (its normal's z
    component non-zero, one sign for all): the surface is a graph over the xy plane."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    n = n[np.linalg.norm(n, axis=1) > 0]
    return len(n) > 0 and (bool((n[:, 2] > 0).all()) or bool((n[:, 2] < 0).all()))


def principal_frame(vertices, triangles, density=None):
    """The frame of the surface's principal axes of mass (module notes): centre of mass, axes by
    decreasing second moment, each axis's largest component made positive."""
    density = None if density is None else np.asarray(density, dtype=np.float64).reshape(-1)
    mass = _triangle_masses(vertices, triangles, density)
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    total = float(mass.sum())
    centre = (mass[:, None] * (a + b + c) / 3.0).sum(axis=0) / total
    a, b, c = a - centre, b - centre, c - centre
    s = a + b + c
    # Second moment of a triangle of uniform density about the origin: m/12 (sum v v^T + s s^T).
    moment = np.einsum("t,ti,tj->ij", mass / 12.0, s, s)
    for v in (a, b, c):
        moment += np.einsum("t,ti,tj->ij", mass / 12.0, v, v)
    values, vectors = np.linalg.eigh(moment)
    order = np.argsort(-values, kind="stable")
    axes = vectors[:, order].T.copy()
    for k in range(2):
        if axes[k, np.argmax(np.abs(axes[k]))] < 0:
            axes[k] = -axes[k]
    axes[2] = np.cross(axes[0], axes[1])
    return Frame("principal", centre, axes)


def choose_frame(name, vertices, triangles, density=None):
    """The frame called ``name`` (FRAMES): "auto" is "xy" for a height field, else
    "principal". Raises ValueError for another name."""
    if name not in FRAMES:
        raise ValueError("frame must be one of %s, not %r" % (", ".join(FRAMES), name))
    if name == "auto":
        name = "xy" if is_height_field(vertices, triangles) else "principal"
    return xy_frame() if name == "xy" else principal_frame(vertices, triangles, density)
