# SPDX-License-Identifier: GPL-2.0-or-later
"""The certificate of the merged result (no Dask, no bpy): every cell a check window computed on
its own surface is that cell in the restricted power diagram of all samples on the whole surface.

A check window k has the free box F_k (its tile: the free boxes are a partition of the (u, v)
plane), the surface box G_k (F_k grown by the halo), the surface S_k over G_k and the sites over
G_k. Write pow_j(x) = |x - x_j|^2 - w_j, C_j the cell of j computed on S_k and r_j its reach (the
largest |x - x_j| over C_j, capscatter_rpd_reach). Distances in (u, v) never exceed those in
space, which is all the argument needs of the frame. For an own site i of window k (x_i over
F_k), D_i is the (u, v) distance from x_i to the outside of G_k and, for another window m,
d_im = max(D_i, (u, v) distance from x_i to F_m): no point over F_m outside G_k, and no site
over F_m outside G_k, is nearer than d_im to x_i in space.

1. A bound of the diagram's power over each free box. A point x of the surface over F_m lies in
   some computed cell C_j of window m, so the smallest power distance of all samples at x is at
   most pow_j(x) <= b_j^2 - w_j, b_j the reach of the part of C_j over F_m (the box reach of
   capscatter_rpd_reach). Hence P_m = max over the cells j of window m with a part over F_m of
   b_j^2 - w_j bounds the power of the whole diagram everywhere over F_m.
2. The global cell of i lies in S_k. A point x over F_m outside G_k in the global cell has
   pow_i(x) <= P_m, so |x - x_i|^2 <= P_m + w_i; none exists when d_im^2 > P_m + w_i for every
   m != k (points over F_k are in S_k).
3. No site outside G_k takes a point of C_i. Such a site j lies over some F_m, m != k, at least
   d_im from x_i, so at least d_im - r_i from every point x of C_i: pow_j(x) >= (d_im - r_i)^2
   - W_m, W_m the largest weight over F_m, while pow_i(x) <= r_i^2 - w_i on C_i.
With 2 and 3 the global cell of i is C_i: the global cell is within S_k and cut by at least the
window's sites (so within C_i), and nothing outside the window cuts C_i. Every inequality is
checked with a relative margin far above rounding.
"""

import numpy as np

MARGIN = 1e-9


def distance_to_box(xy, box):
    """(u, v) distance [n] of the points xy [n, 2] to the box (x0, x1, y0, y1) (0 inside)."""
    x0, x1, y0, y1 = box
    dx = np.maximum(np.maximum(x0 - xy[:, 0], xy[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - xy[:, 1], xy[:, 1] - y1), 0.0)
    return np.hypot(dx, dy)


def depth_in_box(xy, box):
    """(u, v) distance [n] from the points xy [n, 2] inside the box to its outside (inf when
    every side is infinite)."""
    x0, x1, y0, y1 = box
    return np.minimum(np.minimum(xy[:, 0] - x0, x1 - xy[:, 0]), np.minimum(xy[:, 1] - y0, y1 - xy[:, 1]))


def power_bound(weights, box_reach):
    """Step 1 for one window: max of b_j^2 - w_j over its cells j with a part over the free box
    (box_reach [n] > 0; -inf when none). weights, box_reach: [n] of the window's sites."""
    over = box_reach > 0
    if not over.any():
        return -np.inf
    return float(np.max(box_reach[over] ** 2 - weights[over]))


def needed_distance(weights, reach, bound, top_weight):
    """The distance d_im [n] that steps 2 and 3 need between the own sites of window k and
    window m != k: max(sqrt(P_m + w_i), r_i + sqrt(r_i^2 - w_i + W_m)) (negative radicands as
    0). weights, reach [n] of the own sites; bound: P_m; top_weight: W_m (-inf: no site)."""
    need = np.sqrt(np.maximum(bound + weights, 0.0))
    if np.isfinite(top_weight):
        need = np.maximum(need, reach + np.sqrt(np.maximum(reach * reach - weights + top_weight, 0.0)))
    return need


def certify_windows(windows, parts, results, xy, weights):
    """Steps 1 to 3 over all check windows. windows: (free box, surface box) per window, the
    free boxes a partition of the plane; parts: (ids [k] of the window's sites, own flags [k]);
    results: per window the reach [own] of its own cells and its power bound P_m
    (tasks.cell_reach); xy [n, 2], weights [n] of all samples. Returns (certified flags [n],
    the least ratio of d_im to the distance it needs over all own sites and windows m)."""
    bounds = [r["bound"] for r in results]
    tops = []
    for (ids, own) in parts:
        tops.append(float(weights[ids[own]].max()) if own.any() else -np.inf)
    flags = np.zeros(len(xy), bool)
    least = np.inf
    for k, ((free_k, surface_k), (ids, own), r) in enumerate(zip(windows, parts, results)):
        if not own.any():
            continue
        mine = ids[own]
        depth = depth_in_box(xy[mine], surface_k)
        ratio = np.full(len(mine), np.inf)
        for m, (free_m, _) in enumerate(windows):
            if m == k:
                continue
            d = np.maximum(depth, distance_to_box(xy[mine], free_m))
            need = needed_distance(weights[mine], r["reach"], bounds[m], tops[m])
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.minimum(ratio, np.where(need > 0, d / need, np.inf))
        flags[mine] = ratio > 1 + MARGIN
        least = min(least, float(ratio.min()))
    return flags, least
