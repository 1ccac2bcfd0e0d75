"""Masks, corner splitting and image lookup without Blender: masks.py and the library calls
the add-on makes for it (capscatter_mask_evaluate, capscatter_split_corners)."""

import math
import os
import sys

import numpy as np
import pytest

from conftest import ROOT

BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
os.environ.setdefault("CAPSCATTER_LIBRARY", os.path.join(BUILD, "lib", "libcapscatter.so"))

from capacity_scatter import masks, native  # noqa: E402
from capacity_scatter.parameters import ScatterError  # noqa: E402


def test_no_bpy_imported():
    assert "bpy" not in sys.modules


def _mesh(vertices, triangles):
    return native.Mesh(np.asarray(vertices, np.float64), np.asarray(triangles, np.int32))


def test_library_masks_per_corner():
    # A flat triangle, a 45-degree one rising along x from x = 1, a vertical one.
    v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (2, 0, 1), (0, 0, 1)]
    mesh = _mesh(v, [(0, 1, 2), (1, 4, 3), (0, 1, 5)])
    try:
        assert mesh.mask(native.MASK_SLOPE, 0, 30).tolist() == [[1] * 3, [0] * 3, [0] * 3]
        assert np.allclose(mesh.mask(native.MASK_SLOPE, 0, 30, 30)[:, 0], [1, 0.5, 0])
        alt = mesh.mask(native.MASK_ALTITUDE, 0.5, 2.0, 0.0, z_offset=0.25)
        assert alt.tolist() == [[0, 0, 0], [0, 1, 0], [0, 0, 1]]
        zone = native.Zone(np.array([[0.0, 0.0, 0.0]]))
        try:
            avoid = mesh.mask(native.MASK_AVOID, 1.0, 0.0, 1.0, zone=zone)
            attract = mesh.mask(native.MASK_ATTRACT, 1.0, 0.0, 1.0, zone=zone)
        finally:
            zone.close()
        d = np.linalg.norm(np.asarray(v, float), axis=1)[[0, 1, 2, 1, 4, 3, 0, 1, 5]]
        assert np.allclose(avoid.ravel(), np.clip(d - 1.0, 0, 1))
        assert np.allclose(attract, 1 - avoid)
    finally:
        mesh.close()


def test_library_split_reproduces_corner_values_exactly():
    rng = np.random.default_rng(1)
    v = rng.random((6, 3))
    t = np.array([[0, 1, 2], [2, 1, 3], [3, 4, 2], [4, 5, 2]], np.int32)
    corner = rng.random((4, 3))
    corner[1, 1] = corner[0, 1]          # shared value at vertex 1: no copy needed there
    mesh = _mesh(v, t)
    try:
        v2, t2, d = mesh.split_corners(corner)
        v3, t3, d3 = mesh.split_corners(np.ones((4, 3)))
    finally:
        mesh.close()
    assert np.array_equal(v2[t2], v[t])  # same positions at every corner
    assert np.array_equal(d[t2], corner)  # the exact value at every corner
    assert np.array_equal(v2[:6], v)     # the original vertices keep their indices
    assert len(v2) == len(np.unique(np.stack([t.ravel(), corner.ravel()], 1), axis=0))
    assert np.array_equal(v3, v) and np.array_equal(t3, t) and np.all(d3 == 1)


# (parameter of masks.py, capscatter_mask kind, field): the library's domain is the table's.
_DOMAINS = [(masks.SLOPE_MIN, native.MASK_SLOPE, "low"), (masks.SLOPE_MAX, native.MASK_SLOPE, "high"),
            (masks.SLOPE_FALLOFF, native.MASK_SLOPE, "falloff"),
            (masks.ALTITUDE_MIN, native.MASK_ALTITUDE, "low"),
            (masks.ALTITUDE_MAX, native.MASK_ALTITUDE, "high"),
            (masks.ALTITUDE_FALLOFF, native.MASK_ALTITUDE, "falloff"),
            (masks.PROXIMITY_DISTANCE, native.MASK_AVOID, "low"),
            (masks.PROXIMITY_FALLOFF, native.MASK_AVOID, "falloff")]


@pytest.mark.parametrize("param,kind,field", _DOMAINS, ids=[d[0].name for d in _DOMAINS])
def test_library_mask_domains_match_the_table(param, kind, field):
    mesh = _mesh([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)])
    zone = native.Zone(np.array([[0.0, 0.0, 1.0]]))
    try:
        for bound in (param.lo, param.hi):
            for value in (bound, math.nextafter(bound, -math.inf), math.nextafter(bound, math.inf)):
                # the other bound at its extreme, so only this value decides
                args = dict(low=0.0, high=0.0, falloff=0.0)
                if kind == native.MASK_SLOPE:
                    args.update(low=0.0, high=180.0)
                elif kind == native.MASK_ALTITUDE:
                    args.update(low=-1e12, high=1e12)
                args[field] = value
                try:
                    param.check(value)
                    table = True
                except ScatterError:
                    table = False
                try:
                    mesh.mask(kind, zone=zone, **args)
                    library = True
                except native.NativeError as ex:
                    assert native.STATUS_NAMES[ex.status] == "invalid argument"
                    library = False
                assert library == table, (field, value)
    finally:
        zone.close()
        mesh.close()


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
