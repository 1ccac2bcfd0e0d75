"""Masks, corner splitting and image lookup without Blender (masks.py)."""

import sys

import numpy as np
import pytest

from capacity_scatter import masks
from capacity_scatter.parameters import ScatterError


def test_no_bpy_imported():
    assert "bpy" not in sys.modules


def test_band_hard_and_with_falloff():
    v = np.array([-2.0, -0.5, 0.0, 1.0, 2.0, 2.5, 4.0])
    assert masks.band(v, 0.0, 2.0, 0.0).tolist() == [0, 0, 1, 1, 1, 0, 0]
    assert np.allclose(masks.band(v, 0.0, 2.0, 1.0), [0, 0.5, 1, 1, 1, 0.5, 0])


def test_proximity_avoid_and_attract():
    d = np.array([0.0, 1.0, 1.5, 2.0, 3.0])
    assert np.allclose(masks.proximity(d, "AVOID", 1.0, 1.0), [0, 0, 0.5, 1, 1])
    assert np.allclose(masks.proximity(d, "ATTRACT", 1.0, 1.0), [1, 1, 0.5, 0, 0])
    assert masks.proximity(d, "AVOID", 1.0, 0.0).tolist() == [0, 1, 1, 1, 1]


def test_face_slopes():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 1], [0, 0, 0]], np.float64)
    t = np.array([[0, 1, 2], [0, 2, 1], [0, 1, 3], [0, 4, 1]])
    s = masks.face_slopes(v, t)
    assert s[0] == pytest.approx(0.0)
    assert s[1] == pytest.approx(180.0)
    assert s[2] == pytest.approx(90.0)
    assert s[3] == 0.0   # degenerate


def test_split_corners_reproduces_corner_values_exactly():
    rng = np.random.default_rng(1)
    v = rng.random((6, 3))
    t = np.array([[0, 1, 2], [2, 1, 3], [3, 4, 2], [4, 5, 2]], np.int32)
    corner = rng.random((4, 3))
    corner[1, 1] = corner[0, 1]          # shared value at vertex 1: no copy needed there
    v2, t2, d = masks.split_corners(v, t, corner)
    assert np.array_equal(v2[t2], v[t])  # same positions at every corner
    assert np.array_equal(d[t2], corner)  # the exact value at every corner
    assert np.array_equal(v2[:6], v)     # the original vertices keep their indices
    # vertex 1 keeps one copy, every other corner value got its own
    assert len(v2) == len(np.unique(np.stack([t.ravel(), corner.ravel()], 1), axis=0))


def test_split_corners_without_difference_is_the_identity():
    v = np.eye(3)
    t = np.array([[0, 1, 2]], np.int32)
    v2, t2, d = masks.split_corners(v, t, np.array([[0.5, 0.25, 1.0]]))
    assert v2 is v and t2 is t
    assert d.tolist() == [0.5, 0.25, 1.0]


def test_sample_image_pixel_centres_and_wrap():
    px = np.zeros((2, 4, 4), np.float32)
    px[:, :, 0] = np.arange(4)[None, :]        # red = column
    px[:, :, 1] = np.array([0.0, 10.0])[:, None]  # green = row
    uv = np.array([[0.125, 0.25], [0.375, 0.75], [0.25, 0.25], [0.0, 0.25], [1.125, 0.25]])
    r = masks.sample_image(px, uv, "R")
    assert np.allclose(r, [0, 1, 0.5, 1.5, 0])   # 0.0 wraps between the last and first column
    assert np.allclose(masks.sample_image(px, uv[:2], "G"), [0, 10])
    assert np.allclose(masks.sample_image(px, uv[:2], "VALUE"), [0, 10])


def test_mask_dicts_are_checked():
    ok = masks.mask_spec_from_dict(dict(kind="slope", min=0, max=30), None)
    assert (ok.kind, ok.lo, ok.hi, ok.falloff) == ("SLOPE", 0.0, 30.0, 0.0)
    resolve = lambda value, label: list(value)  # noqa: E731
    p = masks.mask_spec_from_dict(dict(kind="PROXIMITY", objects=["a"], mode="attract"), resolve)
    assert (p.mode, p.objects, p.distance) == ("ATTRACT", ("a",), 1.0)
    for bad, words in [(dict(kind="SLOPE", min=40, max=30), "above max"),
                       (dict(kind="SLOPE", max=200), "slope max must be"),
                       (dict(kind="ALTITUDE", falloff=-1), "altitude falloff"),
                       (dict(kind="HEIGHT"), "mask kind"),
                       (dict(kind="SLOPE", maximum=3), "unknown keys"),
                       (dict(kind="PROXIMITY", objects=[], distance=1), "no objects"),
                       (dict(kind="PROXIMITY", objects=["a"], mode="near"), "mode")]:
        with pytest.raises(ScatterError, match=words):
            masks.mask_spec_from_dict(bad, resolve)
    with pytest.raises(ScatterError, match="exclusion distance"):
        masks.exclusion_spec(["a"], -1.0, None, resolve)
    with pytest.raises(ScatterError, match="exclusion tolerance"):
        masks.exclusion_spec(["a"], 1.0, 0.0, resolve)
    assert masks.exclusion_spec(None, 1.0, None, resolve) is None


def test_automatic_tolerance_is_a_tenth_of_the_spacing():
    # hexagonal cells of area 1: spacing sqrt(2 / sqrt 3)
    assert masks.automatic_tolerance(100.0, 100) == pytest.approx(0.1 * (2 / 3 ** 0.5) ** 0.5)
