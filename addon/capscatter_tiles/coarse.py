# SPDX-License-Identifier: GPL-2.0-or-later
"""The coarse step of the sweeps (a two-level Schwarz method, as in Toselli and Widlund's
domain decomposition): a smooth weight field dw = sum_a s_a phi_a over a lattice of bilinear hat
functions phi_a (half a tile apart), with s solving the Galerkin system

    (Phi^T L Phi) s = Phi^T (t - m),   sum_a s_a = 0,

L the coupling Laplacian of the global diagram (capscatter_rpd_hessian: dm_i / dw_j = -c_ij,
dm_i / dw_i = sum_j c_ij). A window solve moves its free cells' mass imbalance onto the held
cells around it, so the windows alone pass a smooth imbalance between tile centres and seams and
halve it per sweep; the coarse step moves it across the grid at once.

The hats are functions of (u, v), the plane the tiles cut. On a closed model that plane's two
sides (the model's front and back) hold different cells with the same hats, and an imbalance
between them is a mode the windows only pass on through the silhouette; a lattice of two layers
(one set of hats where w >= 0, one where w < 0, w the third coordinate of the frame) makes it a
coarse mode too. Any set of functions adding up to 1 at every point serves the Galerkin system.

Each check window adds the part of Phi^T L Phi of the pairs it owns (galerkin_part); the client
adds the parts in window order and solves (step)."""

import numpy as np


class Lattice:
    """(nx + 1) x (ny + 1) nodes spanning the box (x0, x1, y0, y1), in one layer or in two (the
    module notes)."""

    def __init__(self, box, nx, ny, layers=1):
        if layers not in (1, 2):
            raise ValueError("a lattice has 1 or 2 layers, not %r" % layers)
        self.box = tuple(float(b) for b in box)
        self.nx, self.ny = int(nx), int(ny)
        self.layers = layers
        self.plane = (self.nx + 1) * (self.ny + 1)
        self.size = self.layers * self.plane

    def hats(self, points):
        """Node ids [n, 4] and values [n, 4] (adding up to 1) of the points [n, 2] (one layer)
        or [n, 3] (the layer from the sign of the third coordinate)."""
        xy = points[:, :2]
        x0, x1, y0, y1 = self.box
        u = np.clip((xy[:, 0] - x0) / (x1 - x0) * self.nx, 0.0, np.nextafter(self.nx, 0))
        v = np.clip((xy[:, 1] - y0) / (y1 - y0) * self.ny, 0.0, np.nextafter(self.ny, 0))
        i, j = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
        fu, fv = u - i, v - j
        row = self.nx + 1
        ids = np.stack([j * row + i, j * row + i + 1, (j + 1) * row + i, (j + 1) * row + i + 1], axis=1)
        values = np.stack([(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv], axis=1)
        if self.layers == 2:
            ids = ids + self.plane * (points[:, 2] < 0).astype(np.int64)[:, None]
        return ids, values


def galerkin_part(lattice, points, pairs, couplings, owned):
    """sum over the given pairs (i, j) of c_ij (phi(x_i) - phi(x_j)) (phi(x_i) - phi(x_j))^T,
    [size, size], for the pairs with owned [p] set; points as Lattice.hats takes them."""
    ids, values = lattice.hats(points)
    i, j = pairs[owned, 0], pairs[owned, 1]
    c = couplings[owned]
    nodes = np.concatenate([ids[i], ids[j]], axis=1)
    diff = np.concatenate([values[i], -values[j]], axis=1)
    n = lattice.size
    part = np.zeros(n * n)
    for a in range(8):
        for b in range(8):
            part += np.bincount(nodes[:, a] * n + nodes[:, b], weights=c * diff[:, a] * diff[:, b],
                                minlength=n * n)
    return part.reshape(n, n)


def restrict(lattice, points, residual):
    """Phi^T residual [size]: the residual [n] at the points (as Lattice.hats takes them)."""
    ids, values = lattice.hats(points)
    out = np.zeros(lattice.size)
    for a in range(4):
        out += np.bincount(ids[:, a], weights=values[:, a] * residual, minlength=lattice.size)
    return out


def step(lattice, galerkin, points, residual):
    """The weight change [n] at the points (as Lattice.hats takes them) for residual t - m [n]."""
    ids, values = lattice.hats(points)
    n = lattice.size
    rhs = restrict(lattice, points, residual)
    A = galerkin.copy()
    empty = np.diag(A) == 0  # nodes no cell reaches: s = 0 there
    A[empty, empty] = 1.0
    rhs[empty] = 0.0
    system = np.zeros((n + 1, n + 1))
    system[:n, :n] = A
    system[:n, n] = system[n, :n] = 1.0
    s = np.linalg.solve(system, np.append(rhs, 0.0))[:n]
    return (values * s[ids]).sum(axis=1)
