"""Density sources (attributes on points, corners and faces, images), masks (slope, altitude,
proximity, their product), exclusion and the Show Density preview, checked on their results."""

import bmesh
import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object, link, mesh_object, point_data, snapshot

ScatterError = cs.ScatterError


def _cliff(name="Terrain", h=0.25):
    """A strip y in [0, 1]: flat at z = 0 for x in [-2, 0], a 45-degree cliff z = x for x in
    [0, 1], flat at z = 1 for x in [1, 3]; vertices every h along x, two rows along y."""
    xs = np.arange(-2.0, 3.0 + 1e-9, h)
    z = np.clip(xs, 0.0, 1.0)
    verts = [(x, y, zz) for y in (0.0, 1.0) for x, zz in zip(xs, z)]
    n = len(xs)
    faces = [(i, i + 1, n + i + 1, n + i) for i in range(n - 1)]
    return mesh_object(name, verts, faces)


def _surface(obj, **kw):
    return cs.density.read_surface(obj, bpy.context.evaluated_depsgraph_get(), **kw)


def _slope(lo, hi, falloff=0.0):
    return dict(kind="SLOPE", min=lo, max=hi, falloff=falloff)


def test_slope_mask_keeps_every_sample_off_the_cliff():
    terrain = _cliff()
    pts = cs.scatter(terrain, count=200, masks=[_slope(0, 30)], tolerance=TOL, seed=1)
    p = point_data(pts)
    x = p["positions"][:, 0]
    assert len(x) == 200
    assert not np.any((x > 1e-9) & (x < 1 - 1e-9))          # nothing on the cliff
    # Each sample owns 1/200 of the two flats (areas 2 and 2): 100 on each within one sample.
    assert abs(int((x <= 1e-9).sum()) - 100) <= 1
    assert p["mass"].sum() == pytest.approx(4.0, rel=1e-6)
    assert np.allclose(p["mass"], 4.0 / 200, rtol=2 * TOL)


def test_slope_falloff_is_per_face():
    terrain = _cliff()
    s = _surface(terrain, mask_specs=[cs.masks.mask_spec_from_dict(_slope(0, 30, 30), None)])
    d = s.density[s.triangles]
    a, b, c = (s.vertices[s.triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    slope = np.degrees(np.arccos(n[:, 2] / np.linalg.norm(n, axis=1)))
    flat, cliff = slope < 1, np.abs(slope - 45) < 1
    assert np.all(d[flat] == 1.0)
    assert np.allclose(d[cliff], 0.5)            # 15 degrees into a 30-degree falloff


def test_altitude_mask_and_product_with_slope():
    terrain = _cliff()
    alt = dict(kind="ALTITUDE", min=0.5, max=5.0)
    pts = cs.scatter(terrain, count=100, masks=[alt], tolerance=TOL, seed=2)
    z = point_data(pts)["positions"][:, 2]
    assert z.min() >= 0.25 - 1e-9        # vertex rows at z = 0.25 have the mask 0
    pts = cs.scatter(terrain, count=100, masks=[alt, _slope(0, 30)], tolerance=TOL, seed=2)
    x = point_data(pts)["positions"][:, 0]
    assert x.min() >= 1 - 1e-9            # the product: the upper flat only
    assert len(x) == 100


def _curve_line(name, a, b):
    cu = bpy.data.curves.new(name, "CURVE")
    sp = cu.splines.new("POLY")
    sp.points.add(1)
    sp.points[0].co = (*a, 1.0)
    sp.points[1].co = (*b, 1.0)
    return link(bpy.data.objects.new(name, cu))


def test_proximity_to_a_curve_attracts_and_avoids():
    plane = grid_object("Ground", 20, 20, -1, 1, -1, 1)   # cells of 0.1
    line = _curve_line("Line", (0.0, -2.0, 0.0), (0.0, 2.0, 0.0))
    near = dict(kind="PROXIMITY", objects=[line], mode="ATTRACT", distance=0.3, falloff=0.0)
    x = point_data(cs.scatter(plane, count=150, masks=[near], tolerance=TOL))["positions"][:, 0]
    assert np.abs(x).max() <= 0.3 + 0.1 * 2 ** 0.5 + 1e-9   # within one triangle of the band
    far = dict(near, mode="AVOID")
    x = point_data(cs.scatter(plane, count=150, masks=[far], tolerance=TOL))["positions"][:, 0]
    assert np.abs(x).min() >= 0.3 - 0.1 * 2 ** 0.5 - 1e-9


def _box_distance(p, lo, hi):
    return np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0.0), axis=1)


def test_exclusion_no_sample_and_no_mass_within_the_distance():
    plane = grid_object("Ground", 6, 6, -1.5, 1.5, -1.5, 1.5)   # coarse on purpose
    rock = cube_object("Rock", size=0.2)
    rock.location = (0.3, 0.2, 0.15)                            # the box [0.2, 0.4] x ...
    lo, hi = np.array([0.2, 0.1, 0.05]), np.array([0.4, 0.3, 0.25])
    r, tol = 0.5, 0.05
    pts = cs.scatter(plane, count=120, exclude=[rock], exclude_distance=r,
                     exclude_tolerance=tol, tolerance=TOL, seed=3)
    p = point_data(pts)
    assert len(p["positions"]) == 120
    assert _box_distance(p["positions"], lo, hi).min() >= r
    # The sampled surface: every triangle that carries density lies at >= r from the rock
    # (checked on a fine barycentric grid of each), and the density is untouched from r + 2 tol.
    ex = cs.masks.exclusion_spec([rock], r, tol, lambda v, label: v)
    s = _surface(plane, exclusion=ex, count=120)
    k = np.linspace(0, 1, 9)
    u, v = [a.ravel() for a in np.meshgrid(k, k)]
    keep = u + v <= 1
    bary = np.stack([1 - u[keep] - v[keep], u[keep], v[keep]], 1)
    tri = s.vertices[s.triangles]                                # nt x 3 x 3
    pts_on = np.einsum("kc,tcd->tkd", bary, tri)                # nt x k x 3
    dist = _box_distance(pts_on.reshape(-1, 3), lo, hi).reshape(len(tri), -1)
    massive = s.density[s.triangles].max(axis=1) > 0
    assert dist[massive].min() >= r - 1e-12
    assert np.all(s.density[s.triangles][dist.min(axis=1) >= r + 2 * tol] == 1.0)
    # Cell masses by the C ABI: the triangles that come within r of the rock carry no mass at
    # all, so no cell of the result has mass there; on the whole sampled surface they are the
    # result's masses.
    near = dist.min(axis=1) < r
    sub_t = s.triangles[near]
    assert len(sub_t) > 0
    with pytest.raises(cs.native.NativeError, match="mass"):
        cs.native.Mesh(s.vertices, sub_t, s.density)
    mesh = cs.native.Mesh(s.vertices, s.triangles, s.density)
    try:
        masses = mesh.rpd(s.frame_points(p["local"]), p["weight"])[0]
    finally:
        mesh.close()
    assert np.allclose(masses, p["mass"], rtol=1e-6)


def _halves_counts(pts):
    x = point_data(pts)["positions"][:, 0]
    return int((x < 0).sum()), int((x > 0).sum())


@pytest.mark.parametrize("domain,data_type", [("POINT", "FLOAT"), ("CORNER", "FLOAT_COLOR"),
                                              ("FACE", "FLOAT")])
def test_attribute_sources_on_every_domain(domain, data_type):
    plane = grid_object("Ground", 8, 4, -1, 1, -0.5, 0.5)
    me = plane.data
    attr = me.attributes.new("mask", data_type, domain)
    if domain == "POINT":
        x = np.array([v.co.x for v in me.vertices])
    elif domain == "CORNER":
        x = np.array([me.polygons[l_poly].center.x for l_poly in _loop_polygons(me)])
    else:
        x = np.array([p.center.x for p in me.polygons])
    val = np.where(x < 0, 1.0, 0.25)
    if data_type == "FLOAT":
        attr.data.foreach_set("value", val.astype(np.float32))
    else:
        rgba = np.ones((len(val), 4), np.float32)
        rgba[:, :3] = val[:, None]
        attr.data.foreach_set("color", rgba.ravel())
    s = _surface(plane, source="ATTRIBUTE", name="mask")
    cx = s.vertices[s.triangles].mean(axis=1)[:, 0]
    d = s.density[s.triangles]
    if domain == "POINT":   # linear between the vertex columns next to x = 0
        assert np.all(d[cx < -0.25] == 1.0) and np.all(d[cx > 0.25] == 0.25)
    else:                   # exactly per face
        assert np.all(d[cx < 0] == 1.0) and np.all(d[cx > 0] == 0.25)
        left, right = _halves_counts(cs.scatter(plane, count=250, density=("ATTRIBUTE", "mask"),
                                                tolerance=TOL, seed=5))
        assert abs(left - 200) <= 2 and abs(right - 50) <= 2


def _loop_polygons(me):
    out = np.empty(len(me.loops), np.int64)
    for p in me.polygons:
        out[p.loop_start:p.loop_start + p.loop_total] = p.index
    return out


def test_geometry_nodes_attribute_is_read_from_the_evaluated_mesh():
    plane = grid_object("Ground", 8, 4, -1, 1, -0.5, 0.5)
    ng = bpy.data.node_groups.new("mask", "GeometryNodeTree")
    if cs.versions.has_node_interface():
        ng.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        ng.interface.new_socket(name="Geometry", in_out="OUTPUT",
                                socket_type="NodeSocketGeometry")
    else:
        ng.inputs.new("NodeSocketGeometry", "Geometry")
        ng.outputs.new("NodeSocketGeometry", "Geometry")
    gin, gout = ng.nodes.new("NodeGroupInput"), ng.nodes.new("NodeGroupOutput")
    store = ng.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type, store.domain = "FLOAT", "POINT"
    store.inputs["Name"].default_value = "gn_mask"
    pos = ng.nodes.new("GeometryNodeInputPosition")
    sep = ng.nodes.new("ShaderNodeSeparateXYZ")
    ng.links.new(pos.outputs[0], sep.inputs[0])
    value = [s for s in store.inputs if s.name == "Value" and s.type == "VALUE"][0]
    ng.links.new(sep.outputs["X"], value)
    ng.links.new(gin.outputs[0], store.inputs[0])
    ng.links.new(store.outputs[0], gout.inputs[0])
    plane.modifiers.new("mask", "NODES").node_group = ng
    s = _surface(plane, source="ATTRIBUTE", name="gn_mask")
    expect = np.clip(s.vertices[:, 0], 0.0, 1.0)
    assert np.allclose(s.density, expect, atol=1e-6)
    assert "gn_mask" not in plane.data.attributes    # only the evaluated mesh has it


def _uv_plane():
    plane = grid_object("Ground", 8, 4, -1, 1, -0.5, 0.5)
    me = plane.data
    uv = me.uv_layers.new(name="UVMap")
    co = np.array([me.vertices[l.vertex_index].co[:2] for l in me.loops])
    # u runs over [0.25, 0.75] along x (no wrap-around), v fixed.
    uvs = np.stack([0.25 + 0.25 * (co[:, 0] + 1.0), np.full(len(co), 0.5)], 1)
    uv.data.foreach_set("uv", uvs.astype(np.float32).ravel())
    return plane


def test_image_texture_through_the_uv_map():
    plane = _uv_plane()
    w = 16
    img = bpy.data.images.new("ramp", w, 2, float_buffer=True)
    px = np.ones((2, w, 4), np.float32)
    px[:, :, :3] = ((np.arange(w) + 0.5) / w)[None, :, None]   # value = u at pixel centres
    img.pixels.foreach_set(px.ravel())
    s = _surface(plane, source="IMAGE", name="ramp", uv_map="UVMap")
    expect = 0.25 + 0.25 * (s.vertices[:, 0] + 1.0)
    assert np.allclose(s.density, expect, atol=1e-6)
    left, right = _halves_counts(cs.scatter(plane, count=200, density=("IMAGE", img),
                                            tolerance=TOL, seed=6))
    assert left + right == 200
    assert abs(left - 200 * 0.375) <= 4       # integrals 0.375 : 0.625


def test_bad_sources_and_masks_are_clear_errors_and_change_nothing():
    plane = grid_object("Ground", 4, 4, -1, 1, -1, 1)
    plane.data.attributes.new("on_edges", "FLOAT", "EDGE")
    plane.data.attributes.new("ints", "INT", "POINT")
    img = bpy.data.images.new("img", 4, 4)
    empty = link(bpy.data.objects.new("Empty", None))
    big = cube_object("Big", size=1.0)
    big.location = (0.0, 0.0, 0.0)
    before = snapshot()
    cases = [
        (dict(density=("ATTRIBUTE", "missing")), "no attribute 'missing'"),
        (dict(density=("ATTRIBUTE", "on_edges")), "EDGE domain"),
        (dict(density=("ATTRIBUTE", "ints")), "float or color"),
        (dict(density=("IMAGE", img)), "no UV map"),
        (dict(density=("IMAGE", "nope")), "no image 'nope'"),
        (dict(exclude=[empty]), "'Empty' \\(empty\\) is not a mesh"),
        (dict(exclude=[plane]), "cannot be one of its own"),
        (dict(exclude="Nothing"), "neither an object nor a collection"),
        (dict(masks=[dict(kind="PROXIMITY", objects=[empty])]), "is not a curve or mesh"),
        (dict(masks=[_slope(60, 90)]), "zero everywhere"),
        (dict(exclude=[big], exclude_distance=20.0), "zero everywhere"),
        (dict(exclude_distance=1.0), "need exclude"),
    ]
    for kw, words in cases:
        with pytest.raises(ScatterError, match=words):
            cs.scatter(plane, count=10, **kw)
        assert snapshot() == before


def test_panel_settings_scatter_with_masks_and_exclusion():
    terrain = _cliff()
    rock = cube_object("Rock", size=0.2)
    rock.location = (2.0, 0.5, 1.1)
    coll = bpy.data.collections.new("Keep away")
    bpy.context.scene.collection.children.link(coll)
    coll.objects.link(rock)
    st = terrain.capacity_scatter
    st.count = 80
    st.tolerance = TOL
    mk = st.masks
    mk.use_slope = True
    mk.slope_max = np.radians(30.0)
    mk.use_exclusion = True
    mk.exclusion_collection = coll
    mk.exclusion_distance = 0.4
    with bpy.context.temp_override(object=terrain, active_object=terrain):
        assert bpy.ops.capacity_scatter.scatter() == {"FINISHED"}
    p = point_data(st.result)["positions"]
    assert len(p) == 80
    assert not np.any((p[:, 0] > 1e-9) & (p[:, 0] < 1 - 1e-9))
    lo, hi = np.array([1.9, 0.4, 1.0]), np.array([2.1, 0.6, 1.2])
    assert _box_distance(p, lo, hi).min() >= 0.4
    assert not cs.result_info.is_out_of_date(terrain)
    mk.exclusion_distance = 0.3
    assert cs.result_info.is_out_of_date(terrain)
    # The API stores the masks in the panel's settings: the same inputs, not out of date.
    cs.scatter(terrain, count=80, masks=[_slope(0, 30)], exclude=coll, exclude_distance=0.4,
               tolerance=TOL)
    assert mk.use_slope and mk.use_exclusion and mk.exclusion_collection == coll
    assert not cs.result_info.is_out_of_date(terrain)


def test_show_density_previews_and_leaves_the_scene_as_it_was(tmp_path):
    terrain = _cliff()
    st = terrain.capacity_scatter
    st.masks.use_slope = True
    st.masks.slope_max = np.radians(30.0)
    attrs_before = sorted(a.name for a in terrain.data.attributes)
    before = snapshot()
    st.masks.show_density = True
    prev = cs.density_preview.preview_object(terrain)
    assert prev is not None and prev.hide_render
    col = prev.data.color_attributes["density"]
    rgba = np.empty(len(col.data) * 4, np.float32)
    col.data.foreach_get("color", rgba)
    grey = rgba.reshape(-1, 4)[:, 0]
    assert set(np.unique(grey).tolist()) == {0.0, 1.0}       # flats 1, cliff 0
    assert sorted(a.name for a in terrain.data.attributes) == attrs_before
    st.masks.slope_max = np.radians(60.0)                      # a change refreshes it
    prev = cs.density_preview.preview_object(terrain)
    col = prev.data.color_attributes["density"]
    col.data.foreach_get("color", rgba[:len(col.data) * 4])
    assert np.all(rgba.reshape(-1, 4)[:len(col.data), 0] == 1.0)
    st.masks.show_density = False
    st.masks.slope_max = np.radians(30.0)
    assert snapshot() == before
    # Saving never stores a preview.
    st.masks.show_density = True
    path = str(tmp_path / "saved.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    assert not st.masks.show_density and cs.density_preview.preview_object(terrain) is None
    assert snapshot() == before
    with bpy.data.libraries.load(path) as (src, _dst):
        saved = list(src.objects)
    assert not any(n.startswith(cs.density_preview.PREFIX) for n in saved)
