# SPDX-License-Identifier: GPL-2.0-or-later
"""The plan of a tiled scatter (no Dask, no bpy): tiles with exact shares, and sweep windows.

Tiles. The ground plane (xy) is cut into a grid of C columns, each cut into R rows. Counts are
integers per tile and group: each group's count is split over the columns by largest remainder
of their mass, then each column's over its rows. The cuts are then moved, by bisection on the
exact mass over a box (capscatter_mesh_box_mass), until every tile's mass equals the sum of its
samples' global targets t_i = theta_k M / sum_j theta_g(j): a tile sampled on its own (the
library normalizes targets to the surface it is given) then already has the global targets, and
no mass has to travel between tiles.

Windows. Tiles sampled on their own end at their seams; the global diagram of all samples is
reached by sweeps of windows (window_solve.h) over four grids: the tile grid shifted by half a
tile in x and y (windows centred on the tiles' corners), in x only, in y only, and the tile grid
itself. A window's free samples lie in its box shrunk by `gap` on its finite sides; the samples
within `halo` of that free box are held; its surface is the mesh over the free box grown by
`halo`. With gap > halo / 2, two windows of one grid never see each other's free samples, so
they run at once. A point lies in the gap of at most one of the two x offsets and of one of the
two y offsets, so one of the four grids has it free (with tiles wider than 4 gaps); neighbouring
grids overlap by half a tile, so the sweeps converge fast. Lengths are multiples of the spacing
of the largest cells.

Seam bands. A tile sampled on its own relaxes its samples against its cuts, so the first sweep
also moves (Lloyd) the samples within `band` of a cut, and only those, in three families of
windows, each about a tile long so that its held weights stay close together: along each x
cut, one window per row, ended `gap` short of the middle of each crossing with the two columns'
y cuts; along each column's y cuts, ended `gap` short of the column's x cuts; then one window
around each crossing, `band` beyond both y cuts meeting there (crossings closer than the halo
share one window). Every point within `band` of a cut is free in one of them (with gap < band).
Tiles wider than 2 band + halo keep the windows of each family apart.
"""

import math

import numpy as np

INF = math.inf


def largest_remainder(count, shares):
    """``count`` split in proportion to ``shares`` (>= 0, not all 0): integers adding up to
    ``count``; the largest fractional parts get the remaining units, ties to the lower index."""
    shares = np.asarray(shares, dtype=np.float64)
    total = float(shares.sum())
    if not total > 0:
        raise ValueError("nothing to apportion %d samples to (all shares are 0)" % count)
    quota = count * shares / total
    base = np.floor(quota).astype(np.int64)
    rest = int(count - base.sum())
    order = sorted(range(len(shares)), key=lambda i: (-(quota[i] - base[i]), i))
    for i in order[:rest]:
        base[i] += 1
    return base


def bisect_cut(mass_below, target, lo, hi):
    """The smallest double x in (lo, hi] (to the last bit) with mass_below(x) >= target, for a
    non-decreasing mass_below."""
    while True:
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            return hi
        if mass_below(mid) < target:
            lo = mid
        else:
            hi = mid


class TilePlan:
    """columns [C + 1] x cuts (-inf, ..., inf); rows [C] lists of R + 1 y cuts; counts [C, R, K]
    samples per tile and group; unit: the mass of capacity 1 (t_i = theta_k unit)."""

    def __init__(self, columns, rows, counts, unit, bbox):
        self.columns = columns
        self.rows = rows
        self.counts = counts
        self.unit = unit
        self.bbox = bbox  # (xmin, xmax, ymin, ymax) of the vertices

    @property
    def shape(self):
        return self.counts.shape[0], self.counts.shape[1]

    def tile_box(self, c, r):
        return (self.columns[c], self.columns[c + 1], self.rows[c][r], self.rows[c][r + 1])

    def tiles(self):
        """(index, (c, r), box) of every tile, column-major: the tile order of the result."""
        C, R = self.shape
        return [(c * R + r, (c, r), self.tile_box(c, r)) for c in range(C) for r in range(R)]


def _even_cuts(lo, hi, parts):
    return [lo + (hi - lo) * i / parts for i in range(1, parts)]


def plan_tiles(mesh, bbox, group_counts, group_capacity, columns, rows):
    """The tile grid of ``columns`` x ``rows`` tiles over ``bbox`` (xmin, xmax, ymin, ymax) of
    ``mesh`` (a native.Mesh), with exact shares (see the module notes). Raises ValueError when a
    tile would get no sample."""
    counts = np.asarray(group_counts, dtype=np.int64)
    theta = np.asarray(group_capacity, dtype=np.float64)
    _, total_mass = mesh.measure()
    unit = total_mass / float(np.dot(counts, theta))
    xmin, xmax, ymin, ymax = bbox

    def split(box_of, lo, hi, parts, group_totals):
        """Counts [parts, K] and the exact cuts (parts + 1, infinite ends) along one axis."""
        nominal = [-INF] + _even_cuts(lo, hi, parts) + [INF]
        masses = [mesh.box_mass(box_of(nominal[i], nominal[i + 1])) for i in range(parts)]
        per = np.stack([largest_remainder(int(n), masses) if n else np.zeros(parts, np.int64)
                        for n in group_totals], axis=1)
        cuts = [-INF]
        below = 0.0
        for i in range(parts - 1):
            below += float(np.dot(per[i], theta)) * unit
            cuts.append(bisect_cut(lambda x: mesh.box_mass(box_of(-INF, x)), below, lo, hi))
        return per, cuts + [INF]

    per_column, xcuts = split(lambda a, b: (a, b, -INF, INF), xmin, xmax, columns, counts)
    tile_counts = np.zeros((columns, rows, len(counts)), np.int64)
    ycuts = []
    for c in range(columns):
        x0, x1 = xcuts[c], xcuts[c + 1]
        per_row, cuts = split(lambda a, b: (x0, x1, a, b), ymin, ymax, rows, per_column[c])
        tile_counts[c] = per_row
        ycuts.append(cuts)
    for c in range(columns):
        for r in range(rows):
            if tile_counts[c, r].sum() == 0:
                raise ValueError("tile (%d, %d) gets no sample: use fewer tiles" % (c, r))
    return TilePlan(xcuts, ycuts, tile_counts, unit, bbox)


def tile_mass_error(mesh, plan, group_capacity):
    """The largest |mass of a tile - sum of its samples' targets| / that sum: rounding, unless a
    cut fell on a face lying in a cutting plane, where the mass jumps and no cut splits it (the
    tile's samples then start at other capacities, which the sweeps correct)."""
    theta = np.asarray(group_capacity, dtype=np.float64)
    errors = []
    for _, (c, r), box in plan.tiles():
        target = float(np.dot(plan.counts[c, r], theta)) * plan.unit
        errors.append(abs(mesh.box_mass(box) - target) / target)
    return max(errors)


def narrowest_tile(plan):
    """The smallest width or height of a tile (outer tiles measured to the bounding box)."""
    xmin, xmax, ymin, ymax = plan.bbox
    sizes = []
    for _, _, (x0, x1, y0, y1) in plan.tiles():
        sizes.append(min(x1, xmax) - max(x0, xmin))
        sizes.append(min(y1, ymax) - max(y0, ymin))
    return min(sizes)


def _finite_mid(a, b, lo, hi):
    return 0.5 * ((a if a != -INF else lo) + (b if b != INF else hi))


def shrink(box, d):
    """box moved in by d on its finite sides (infinite sides stay)."""
    x0, x1, y0, y1 = box
    return (x0 + d, x1 - d, y0 + d, y1 - d)


def grow(box, d):
    x0, x1, y0, y1 = box
    return (x0 - d, x1 + d, y0 - d, y1 + d)


def in_box(xy, box):
    """Flags [n] of the points xy [n, 2] in the half-open box [x0, x1) x [y0, y1) (closed at
    infinite ends)."""
    x, y = xy[:, 0], xy[:, 1]
    x0, x1, y0, y1 = box
    return (x >= x0) & ((x < x1) | (x1 == INF)) & (y >= y0) & ((y < y1) | (y1 == INF))


class Window:
    """free: the box of its free samples; surface: the box of its surface (and held samples)."""

    def __init__(self, name, free, surface):
        self.name = name
        self.free = free
        self.surface = surface


def shifted_windows(plan, shift_x, shift_y, gap, halo):
    """One grid of windows: the tile grid, its x cuts moved to the columns' centres when
    ``shift_x`` (C + 1 columns then), its y cuts to the rows' centres when ``shift_y`` (each
    window's y cuts: the mean over the tile columns it spans)."""
    C, R = plan.shape
    xmin, xmax, ymin, ymax = plan.bbox
    if shift_x:
        xc = [_finite_mid(plan.columns[c], plan.columns[c + 1], xmin, xmax) for c in range(C)]
        xs = [-INF] + xc + [INF]
    else:
        xs = list(plan.columns)
    windows = []
    for d in range(len(xs) - 1):
        beside = [c for c in ((d - 1, d) if shift_x else (d,)) if 0 <= c < C]
        if shift_y:
            inner = [[_finite_mid(plan.rows[c][r], plan.rows[c][r + 1], ymin, ymax) for r in range(R)]
                     for c in beside]
        else:
            inner = [plan.rows[c][1:-1] for c in beside]
        ys = [-INF] + [float(y) for y in np.mean(np.asarray(inner, dtype=np.float64), axis=0)] + [INF]
        for e in range(len(ys) - 1):
            free = shrink((xs[d], xs[d + 1], ys[e], ys[e + 1]), gap)
            if free[0] < free[1] and free[2] < free[3]:
                windows.append(Window("window %d.%d" % (d, e), free, grow(free, halo)))
    return windows


def _crossing(plan, c, r):
    """(lowest, highest) y of the r-th y cuts of the two columns beside x cut c."""
    a, b = plan.rows[c - 1][r], plan.rows[c][r]
    return min(a, b), max(a, b)


def _merged_spans(spans, apart):
    """Spans (lo, hi), ascending by lo, with those closer than ``apart`` joined."""
    out = []
    for lo, hi in spans:
        if out and lo - out[-1][1] <= apart:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def seam_bands(plan, band, gap, halo):
    """The three families of seam windows (module notes): the free boxes within ``band`` of each
    finite x cut, a row long, ended ``gap`` short of the crossings with the y cuts; within
    ``band`` of each column's finite y cuts, ended ``gap`` short of the column's x cuts; and the
    crossings, ``band`` (at least ``gap``) beyond the two y cuts meeting an x cut there."""
    C, R = plan.shape
    reach = max(band, gap)
    along_x, crossings = [], []
    for c in range(1, C):
        x = plan.columns[c]
        middles = [-INF] + [0.5 * sum(_crossing(plan, c, r)) for r in range(1, R)] + [INF]
        for r in range(R):
            free = (x - band, x + band, middles[r] + gap, middles[r + 1] - gap)
            if free[2] < free[3]:
                along_x.append(Window("seam x %d.%d" % (c, r), free, grow(free, halo)))
        spans = [(lo - reach, hi + reach) for lo, hi in (_crossing(plan, c, r) for r in range(1, R))]
        for k, (lo, hi) in enumerate(_merged_spans(spans, halo)):
            free = (x - band, x + band, lo, hi)
            crossings.append(Window("seam crossing %d.%d" % (c, k), free, grow(free, halo)))
    along_y = []
    for c in range(C):
        for r in range(1, R):
            y = plan.rows[c][r]
            free = shrink((plan.columns[c], plan.columns[c + 1], y - band - gap, y + band + gap), gap)
            along_y.append(Window("seam y %d.%d" % (c, r), free, grow(free, halo)))
    return [("seams x", along_x), ("seams y", along_y), ("seam crossings", crossings)]


def check_windows(plan, halo):
    """The tiles themselves (a partition of the plane) with their halos: where the merged
    result is checked."""
    return [Window("check %d" % i, box, grow(box, halo)) for i, _, box in plan.tiles()]
