"""The tiled runner's tests: run by build/tiles-venv's Python (scripts/tiles_venv.sh), with
addon/ on the path (capscatter_tiles finds the add-on's ctypes binding and library there)."""

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ADDON = os.path.join(ROOT, "addon")
if ADDON not in sys.path:
    sys.path.insert(0, ADDON)


def terrain(n=30, size=10.0):
    """A height field over [0, size]^2: n x n quads, two triangles each."""
    xs = np.linspace(0.0, size, n + 1)
    X, Y = np.meshgrid(xs, xs)
    Z = 0.8 * np.sin(0.7 * X) * np.cos(0.5 * Y)
    V = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    F = []
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            F += [(a, a + 1, a + n + 2), (a, a + n + 2, a + n + 1)]
    return V, np.array(F, dtype=np.int32)


def write_off(path, V, F):
    """The surface as ASCII OFF at path, every digit of the vertices kept."""
    with open(path, "w") as f:
        f.write("OFF\n%d %d 0\n" % (len(V), len(F)))
        f.writelines("%.17g %.17g %.17g\n" % tuple(v) for v in V)
        f.writelines("3 %d %d %d\n" % tuple(t) for t in F)


@pytest.fixture(scope="session")
def surface():
    return terrain()


def standing_torus(major=4.0, minor=1.0, segments=64, sides=24):
    """A closed torus in the xz plane (axis along y): not a height field, and thin along y, so
    tiles of the xy plane cannot split it while those of its principal frame (x, z) can."""
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    b = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    A, B = np.meshgrid(a, b, indexing="ij")
    ring = major + minor * np.cos(B)
    V = np.c_[(ring * np.cos(A)).ravel(), (minor * np.sin(B)).ravel(), (ring * np.sin(A)).ravel()]
    F = []
    for i in range(segments):
        for j in range(sides):
            p, q = i * sides + j, ((i + 1) % segments) * sides + j
            pn, qn = i * sides + (j + 1) % sides, ((i + 1) % segments) * sides + (j + 1) % sides
            F += [(p, q, qn), (p, qn, pn)]
    return V, np.array(F, dtype=np.int32)
