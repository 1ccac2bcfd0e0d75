"""Tile plans without Dask: exact shares per tile, windows that cover every point."""

import numpy as np
import pytest

from capscatter_tiles import plan as tp
from capscatter_tiles.binding import native


def test_largest_remainder_adds_up_and_breaks_ties_by_index():
    assert list(tp.largest_remainder(10, [1, 1, 1])) == [4, 3, 3]
    assert list(tp.largest_remainder(7, [0.5, 0.25, 0.25])) == [3, 2, 2]
    assert tp.largest_remainder(0, [1, 2]).sum() == 0
    rng = np.random.default_rng(3)
    for _ in range(50):
        shares = rng.random(7)
        n = int(rng.integers(1, 1000))
        got = tp.largest_remainder(n, shares)
        assert got.sum() == n
        assert np.all(np.abs(got - n * shares / shares.sum()) < 1)
    with pytest.raises(ValueError):
        tp.largest_remainder(3, [0, 0])


def test_tiles_hold_exactly_the_mass_of_their_samples(surface):
    V, F = surface
    rho = 1.0 + 0.3 * V[:, 0]  # a density ramp moves the cuts away from even positions
    mesh = native().Mesh(V, F, rho)
    counts, theta = np.array([500, 70]), np.array([1.0, 4.0])
    bbox = (0.0, 10.0, 0.0, 10.0)
    plan = tp.plan_tiles(mesh, bbox, counts, theta, 3, 2)
    assert plan.counts.shape == (3, 2, 2)
    assert list(plan.counts.sum(axis=(0, 1))) == [500, 70]
    _, total = mesh.measure()
    masses = []
    for _, (c, r), box in plan.tiles():
        target = float(np.dot(plan.counts[c, r], theta)) * plan.unit
        masses.append(mesh.box_mass(box))
        assert masses[-1] == pytest.approx(target, rel=1e-12)
        assert mesh.clip_box(box).measure()[1] == masses[-1]  # the clipped tile, bit for bit
    assert sum(masses) == pytest.approx(total, rel=1e-13)
    # Counts follow the mass (the denser right gets more), so the cuts move from the even ones
    # by a fraction of a cell only.
    per_column = plan.counts.sum(axis=(1, 2))
    assert per_column[0] < per_column[1] < per_column[2]
    assert np.allclose(plan.columns[1:3], [10 / 3, 20 / 3], atol=0.1)


def test_every_point_is_free_in_some_window_grid():
    columns = [-tp.INF, 3.0, 6.5, tp.INF]
    rows = [[-tp.INF, 4.0, tp.INF], [-tp.INF, 5.5, tp.INF], [-tp.INF, 5.0, tp.INF]]
    plan = tp.TilePlan(columns, rows, np.ones((3, 2, 1), np.int64), 1.0, (0.0, 10.0, 0.0, 10.0))
    gap, halo = 0.4, 0.7
    xy = np.random.default_rng(1).random((20000, 2)) * 10
    free = np.zeros(len(xy), bool)
    for sx in (False, True):
        for sy in (False, True):
            windows = tp.shifted_windows(plan, sx, sy, gap, halo)
            count = np.zeros(len(xy), int)
            for w in windows:
                inside = tp.in_box(xy, w.free)
                count += inside
                # No free point of one window lies in another window of the same grid.
                for other in windows:
                    if other is not w:
                        assert not (inside & tp.in_box(xy, other.surface)).any()
            assert count.max() <= 1
            free |= count > 0
    assert free.all()
    # The check windows are a partition.
    count = sum(tp.in_box(xy, w.free).astype(int) for w in tp.check_windows(plan, halo))
    assert (count == 1).all()


def _step():
    """Two unit-wide flats at heights 0 and 1 joined by a wall at x = 1 (its mass at x = 1 only)."""
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [1, 0, 1], [1, 1, 1], [2, 0, 1], [2, 1, 1]], float)
    F = np.array([[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2], [4, 6, 7], [4, 7, 5]], np.int32)
    return V, F


def test_tile_masses_are_exact_unless_a_cut_meets_a_face_in_its_plane(surface):
    V, F = surface
    mesh = native().Mesh(V, F)
    plan = tp.plan_tiles(mesh, (0.0, 10.0, 0.0, 10.0), [500, 70], [1.0, 4.0], 3, 2)
    assert tp.tile_mass_error(mesh, plan, [1.0, 4.0]) < 1e-12
    # The step's columns want half its mass each: the cut lands on the wall, which it cannot split.
    V, F = _step()
    mesh = native().Mesh(V, F)
    plan = tp.plan_tiles(mesh, (0.0, 2.0, 0.0, 1.0), [31], [1.0], 2, 1)
    assert plan.columns[1] == 1.0
    assert tp.tile_mass_error(mesh, plan, [1.0]) > 0.1


def _seam_coverage(plan, band, gap, halo, cuts_x, seed):
    """Asserts that the seam windows free exactly the points within ``band`` of a cut and that
    no window of a family sees another's free points; returns the families."""
    xy = np.random.default_rng(seed).random((20000, 2)) * 10
    column = np.searchsorted(plan.columns, xy[:, 0], side="right") - 1
    near_x = np.min(np.abs(xy[:, 0:1] - np.array(cuts_x)), axis=1) < band
    near_y = np.zeros(len(xy), bool)
    for c in range(plan.shape[0]):
        here = column == c
        for y in plan.rows[c][1:-1]:
            near_y[here] |= np.abs(xy[here, 1] - y) < band
    free = np.zeros(len(xy), bool)
    families = tp.seam_bands(plan, band, gap, halo)
    for _, windows in families:
        for w in windows:
            inside = tp.in_box(xy, w.free)
            free |= inside
            for other in windows:
                if other is not w:
                    assert not (inside & tp.in_box(xy, other.surface)).any()
    assert (free == (near_x | near_y)).all()
    return dict(families)


def test_seam_bands_free_exactly_the_points_near_a_cut():
    columns = [-tp.INF, 3.0, 6.5, tp.INF]
    rows = [[-tp.INF, 4.0, tp.INF], [-tp.INF, 5.5, tp.INF], [-tp.INF, 5.0, tp.INF]]
    plan = tp.TilePlan(columns, rows, np.ones((3, 2, 1), np.int64), 1.0, (0.0, 10.0, 0.0, 10.0))
    _seam_coverage(plan, 0.6, 0.4, 0.7, [3.0, 6.5], seed=2)


def test_seam_windows_along_x_cuts_are_a_tile_long_and_crossings_have_their_own():
    # Three rows whose y cuts differ between the columns; at x = 3 the two crossings' windows
    # would come within a halo of each other, so they share one.
    columns = [-tp.INF, 3.0, 6.5, tp.INF]
    rows = [[-tp.INF, 3.0, 5.4, tp.INF], [-tp.INF, 4.0, 7.0, tp.INF], [-tp.INF, 2.5, 8.5, tp.INF]]
    plan = tp.TilePlan(columns, rows, np.ones((3, 3, 1), np.int64), 1.0, (0.0, 10.0, 0.0, 10.0))
    band, gap, halo = 0.5, 0.3, 0.5
    families = _seam_coverage(plan, band, gap, halo, [3.0, 6.5], seed=3)
    for c, x in ((1, 3.0), (2, 6.5)):
        pieces = [w for w in families["seams x"] if w.free[0] == x - band]
        assert len(pieces) == 3
        middles = [0.5 * (rows[c - 1][r] + rows[c][r]) for r in (1, 2)]
        for w in pieces:  # a piece never spans a crossing
            assert not any(w.free[2] <= m <= w.free[3] for m in middles)
    crossings = [w.free[2:] for w in families["seam crossings"]]
    assert crossings == [(2.5, 7.5), (2.0, 4.5), (6.5, 9.0)]
