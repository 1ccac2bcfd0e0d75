"""The viewport's display subset and camera view bounds (viewport.py), and their settings."""

import numpy as np
import pytest

from capacity_scatter import parameters as P
from capacity_scatter import viewport as V
from capacity_scatter.parameters import ScatterError, ViewportSettings


def shown(ranks, percentage):
    return ranks < V.threshold(percentage)


def test_each_group_shows_its_share_exactly():
    rng = np.random.default_rng(1)
    ids = rng.permutation(1000)
    groups = np.repeat([0, 1, 2], [700, 290, 10])
    ranks = V.display_ranks(ids, groups, seed=3)
    assert ranks.dtype == np.float32 and np.all((ranks > 0) & (ranks < 1))
    for p in (0.0, 0.1, 10.0, 33.3, 50.0, 99.9, 100.0):
        for g, n in ((0, 700), (1, 290), (2, 10)):
            assert np.count_nonzero(shown(ranks, p)[groups == g]) == V.shown_count(n, p)
    assert V.shown_count(700, 10.0) == 70 and V.shown_count(10, 10.0) == 1
    assert V.shown_count(290, 100.0) == 290 and V.shown_count(290, 0.0) == 0


def test_the_subset_follows_the_ids_and_the_seed_not_the_order():
    rng = np.random.default_rng(2)
    ids = rng.permutation(500) + 7
    groups = rng.integers(0, 2, 500)
    ranks = V.display_ranks(ids, groups, seed=5)
    perm = rng.permutation(500)
    again = V.display_ranks(ids[perm], groups[perm], seed=5)
    assert np.array_equal(again, ranks[perm])
    small, large = shown(ranks, 10.0), shown(ranks, 40.0)
    assert np.all(large[small])            # a smaller share shows a subset of a larger one
    other = shown(V.display_ranks(ids, groups, seed=6), 10.0)
    assert np.count_nonzero(other != small) > 0


def test_view_bounds_perspective_and_orthographic():
    # a perspective frame at depth 2: x in [-1, 3], y in [-1, 1] -> at unit depth [-0.5, 1.5]
    corners = [(3, 1, -2), (3, -1, -2), (-1, -1, -2), (-1, 1, -2)]
    u0, v0, uh, vh = V.view_bounds(corners, True, 0.0)
    assert (u0, v0, uh, vh) == (0.5, 0.0, 1.0, 0.5)
    u0, v0, uh, vh = V.view_bounds(corners, True, 0.25)   # a quarter of the width each side
    assert (uh, vh) == (1.0 + 0.5, 0.5 + 0.25)
    u0, v0, uh, vh = V.view_bounds(corners, False, 0.0)
    assert (u0, v0, uh, vh) == (1.0, 0.0, 2.0, 1.0)


def test_viewport_settings_domains():
    s = ViewportSettings()
    assert (s.percentage, s.culling, s.margin, s.filters) == (100.0, "NONE", 0.1, False)
    assert ViewportSettings(percentage=10).filters and ViewportSettings(culling="ALWAYS").filters
    for bad in (-1.0, 100.5, "x", None):
        with pytest.raises(ScatterError, match="display_percentage must be"):
            ViewportSettings(percentage=bad)
    with pytest.raises(ScatterError, match="camera_culling must be one of NONE, VIEWPORT, ALWAYS"):
        ViewportSettings(culling="yes")
    with pytest.raises(ScatterError, match=r"camera_margin must be a number >= 0"):
        ViewportSettings(margin=-0.1)
    assert P.DISPLAY_PERCENTAGE.blender_limits() == {"min": 0.0, "max": 100.0}
