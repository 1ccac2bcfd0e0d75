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


@pytest.fixture(scope="session")
def surface():
    return terrain()
