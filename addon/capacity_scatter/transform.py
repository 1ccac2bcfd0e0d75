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
