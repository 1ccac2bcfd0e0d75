# SPDX-License-Identifier: GPL-2.0-or-later
"""Object-to-world transform of vertex positions, with the same bits in every Blender.

A matrix product through numpy (``@``) may go to BLAS, whose summation order and fused
multiply-adds differ between numpy builds, so the same mesh would give the sampler different
inputs in different Blenders. Here each coordinate is ((m0 x + m1 y) + m2 z) + m3, computed
with separate IEEE double multiplies and adds in that order.
"""

import numpy as np


def world_positions(co, matrix):
    """Inputs: co (n, 3) local positions (any float type), matrix (4, 4) object-to-world
    (rows; a mathutils.Matrix or an array). Outputs: (n, 3) float64 world positions."""
    co = np.asarray(co, dtype=np.float64).reshape(-1, 3)
    m = np.array(matrix, dtype=np.float64).reshape(4, 4)
    x, y, z = co[:, 0:1], co[:, 1:2], co[:, 2:3]
    return ((x * m[:3, 0] + y * m[:3, 1]) + z * m[:3, 2]) + m[:3, 3]


def _linear(v, a):
    """Rows of v (n, 3) times the 3x3 ``a`` (rows), as ((a0 x + a1 y) + a2 z) per coordinate."""
    x, y, z = v[:, 0:1], v[:, 1:2], v[:, 2:3]
    return (x * a[:, 0] + y * a[:, 1]) + z * a[:, 2]


def frame_positions(co, matrix):
    """Inputs: co (n, 3) local positions, matrix (4, 4) object-to-world. Outputs: (n, 3)
    float64 positions in the object's frame: world axes and scale, origin at the object's
    origin (world_positions without the translation)."""
    co = np.asarray(co, dtype=np.float64).reshape(-1, 3)
    m = np.array(matrix, dtype=np.float64).reshape(4, 4)
    return _linear(co, m[:3, :3])


def _inverse3(a):
    """Inverse of a 3x3 matrix by cofactors over the determinant, each entry in a fixed order
    (no LAPACK)."""
    c = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            r = [k for k in range(3) if k != j]
            s = [k for k in range(3) if k != i]
            minor = a[r[0], s[0]] * a[r[1], s[1]] - a[r[0], s[1]] * a[r[1], s[0]]
            c[i, j] = minor if (i + j) % 2 == 0 else -minor
    det = (a[0, 0] * c[0, 0] + a[0, 1] * c[1, 0]) + a[0, 2] * c[2, 0]
    return c / det


def local_positions(frame, matrix):
    """Inverse of frame_positions: (n, 3) frame positions to local ones (float64)."""
    frame = np.asarray(frame, dtype=np.float64).reshape(-1, 3)
    m = np.array(matrix, dtype=np.float64).reshape(4, 4)
    return _linear(frame, _inverse3(m[:3, :3]))


def local_normals(frame_normals, matrix):
    """Unit local normals of (n, 3) frame normals: a local normal n maps to the frame normal
    M^-T n, so n is M^T times the frame normal, renormalised."""
    n = np.asarray(frame_normals, dtype=np.float64).reshape(-1, 3)
    m = np.array(matrix, dtype=np.float64).reshape(4, 4)
    out = _linear(n, m[:3, :3].T.copy())
    length = np.sqrt((out[:, 0] * out[:, 0] + out[:, 1] * out[:, 1]) + out[:, 2] * out[:, 2])
    return out / np.maximum(length, 1e-300)[:, None]
