# SPDX-License-Identifier: GPL-2.0-or-later
"""What the viewport shows of a big result (no bpy): the display percentage's subset and the
camera culling's view bounds. The node tree (instancing.py) applies both.

Display percentage p: sample i is shown when its display rank r_i < p / 100. Ranks are
(k + 1/2) / n_g for the k-th sample of its group g (n_g samples) in the order of a hash of
(stable id, seed): each group shows round(p n_g / 100) samples (halves rounded down), the same
ones for the same ids and seed whatever their order, and a smaller percentage shows a subset of
what a larger one shows.

Camera culling keeps an instance whose origin c (camera space, looking down -Z) lies in the
camera's view widened by the margin: |c.x - u0 s| <= uh s and |c.y - v0 s| <= vh s, with
s = -c.z for a perspective camera (its frame at unit depth) and s = 1 with c.z < 0 for an
orthographic one; (u0, v0) is the centre of the frame and (uh, vh) its half size, widened by
the margin times the frame's width (height) on each side.
"""

import numpy as np

_MASK64 = (1 << 64) - 1


def _mix64(x):
    """splitmix64's finalizer on a uint64 array."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def display_ranks(ids, groups, seed):
    """The display rank in (0, 1) of each sample (float32 [n]), from its stable id, its group
    and the seed (see the module's notes)."""
    ids = np.asarray(ids, np.int64)
    groups = np.asarray(groups, np.int64)
    key = (int(seed) * 0x9E3779B97F4A7C15 + 0x632BE59BD9B4E019) & _MASK64
    with np.errstate(over="ignore"):
        h = _mix64(ids.astype(np.uint64) ^ np.uint64(key))
    ranks = np.empty(len(ids), np.float64)
    for g in np.unique(groups):
        members = np.nonzero(groups == g)[0]
        # by hash, ties (not expected) by id: a function of the ids alone, not of their order
        order = members[np.lexsort((ids[members], h[members]))]
        ranks[order] = (np.arange(len(order)) + 0.5) / len(order)
    return ranks.astype(np.float32)


def shown_count(n, percentage):
    """How many of a group's n samples the display percentage shows (the node tree compares
    the float32 ranks with the float32 threshold, as here)."""
    ranks = ((np.arange(n) + 0.5) / n).astype(np.float32)
    return int(np.count_nonzero(ranks < threshold(percentage)))


def threshold(percentage):
    """The rank below which a sample is shown, as the node tree holds it."""
    return np.float32(percentage / 100.0)


def view_bounds(corners, perspective, margin):
    """(u0, v0, uh, vh) of a camera frame given by its four corners in camera space (x, y, z),
    a perspective frame taken at unit depth, widened by ``margin`` (a fraction of the frame's
    width and height) on each side."""
    c = np.asarray(corners, np.float64)
    if perspective:
        c = c[:, :2] / -c[:, 2:3]
    lo, hi = c[:, :2].min(0), c[:, :2].max(0)
    centre = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo) + margin * (hi - lo)
    return float(centre[0]), float(centre[1]), float(half[0]), float(half[1])
