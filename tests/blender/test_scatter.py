"""Issue 4 acceptance: counts, surface, capacities, painted density, re-scatter, display."""

import math

import bpy
import numpy as np
import pytest
from mathutils.bvhtree import BVHTree

import capacity_scatter as cs
from conftest import (TOL, cube_object, grid_object, instances_by_object, point_data,
                      split_halves_object)


def test_library_loads():
    assert cs.native.load_error() == ""
    assert cs.native.load().capscatter_abi_version() == cs.native.ABI_VERSION


def test_exact_counts_per_group():
    plane = grid_object("Ground", 12, 12, -1, 1, -1, 1)
    plane.modifiers.new("Subdiv", "SUBSURF").levels = 1
    rocks = [cube_object("Rock%d" % k, 0.02 * (k + 1)) for k in range(3)]
    coll = bpy.data.collections.new("Pebbles")
    bpy.context.scene.collection.children.link(coll)
    for k in range(2):
        o = cube_object("Pebble%d" % k, 0.01)
        bpy.context.scene.collection.objects.unlink(o)
        coll.objects.link(o)
    counts = [300, 150, 40, 60]
    pts = cs.scatter(plane, groups=[
        dict(instance=rocks[0], count=counts[0], capacity=1.0),
        dict(instance=rocks[1], count=counts[1], capacity=2.0),
        dict(instance=rocks[2], count=counts[2], capacity=4.0, scale=(0.5, 1.5)),
        dict(instance=coll, count=counts[3], capacity=0.5, scale_to_footprint=True)],
        seed=3, tolerance=TOL)
    d = point_data(pts)
    assert len(pts.data.vertices) == sum(counts)
    assert np.bincount(d["group"], minlength=4).tolist() == counts
    inst = instances_by_object(pts)
    assert inst.get("Rock0") == counts[0]
    assert inst.get("Rock1") == counts[1]
    assert inst.get("Rock2") == counts[2]
    assert inst.get("Pebble0", 0) + inst.get("Pebble1", 0) == counts[3]
    assert sorted(d["id"].tolist()) == list(range(sum(counts)))


def test_total_count_split_by_share():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)
    a, b = cube_object("A"), cube_object("B")
    pts = cs.scatter(plane, count=301, groups=[dict(instance=a, share=2.0),
                                               dict(instance=b, share=1.0)], tolerance=TOL)
    g = point_data(pts)["group"]
    assert np.bincount(g).tolist() == [201, 100]
    assert instances_by_object(pts) == {"A": 201, "B": 100}


def _world_bvh(obj):
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    me = ev.to_mesh()
    m = obj.matrix_world
    verts = [m @ v.co for v in me.vertices]
    me.calc_loop_triangles()
    polys = [tuple(t.vertices) for t in me.loop_triangles]
    ev.to_mesh_clear()
    return BVHTree.FromPolygons(verts, polys), verts


def test_samples_on_evaluated_surface_in_world_space():
    plane = grid_object("Sheet", 16, 16, -1, 1, -1, 1)
    plane.modifiers.new("Subdiv", "SUBSURF").levels = 1
    wave = plane.modifiers.new("Wave", "WAVE")
    wave.height = 0.3
    wave.width = 1.0
    wave.narrowness = 1.0
    plane.location = (3.0, -2.0, 1.0)
    plane.rotation_euler = (0.3, 0.2, 0.1)
    plane.scale = (1.5, 0.7, 1.0)
    rock = cube_object("Rock")
    pts = cs.scatter(plane, count=400, groups=[dict(instance=rock)], tolerance=TOL)
    d = point_data(pts)
    bvh, verts = _world_bvh(plane)
    diag = float(np.linalg.norm(np.ptp(np.array(verts), axis=0)))
    dist = np.array([bvh.find_nearest(p)[3] for p in d["positions"]])
    assert dist.max() < 1e-4 * diag
    # The undeformed plane is not where the samples are (the modifiers were applied).
    flat = BVHTree.FromPolygons([plane.matrix_world @ v.co for v in plane.data.vertices],
                                [tuple(p.vertices) for p in plane.data.polygons])
    flat_dist = np.array([flat.find_nearest(p)[3] for p in d["positions"]])
    assert flat_dist.max() > 0.03 * diag
    # Normals are unit (local space) and, mapped to world space by M^-T, agree with the
    # evaluated surface normal (up to orientation).
    n = d["sample_normal"]
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-3)
    n = n @ np.linalg.inv(np.array(plane.matrix_world)[:3, :3])
    n /= np.linalg.norm(n, axis=1)[:, None]
    face_n = np.array([bvh.find_nearest(p)[1] for p in d["positions"]])
    assert np.median(np.abs(np.sum(face_n * n, axis=1))) > 0.98


def test_capacities_are_world_space_area():
    plane = grid_object("Field", 10, 10, -1, 1, -1, 1)   # 2 x 2 in object space
    plane.scale = (2.0, 3.0, 1.0)                         # 4 x 6 = 24 in world space
    a, b = cube_object("A"), cube_object("B")
    pts = cs.scatter(plane, groups=[dict(instance=a, count=200, capacity=1.0),
                                    dict(instance=b, count=100, capacity=3.0)],
                     tolerance=TOL, seed=5)
    d = point_data(pts)
    cap, mass, g = d["capacity"].astype(float), d["mass"].astype(float), d["group"]
    assert cap.sum() == pytest.approx(24.0, rel=1e-5)
    # theta ratio 3: c * (200 * 1 + 100 * 3) = 24
    assert np.allclose(cap[g == 0], 24.0 / 500.0, rtol=1e-5)
    assert np.allclose(cap[g == 1], 3 * 24.0 / 500.0, rtol=1e-5)
    assert np.max(np.abs(mass - cap) / cap) <= TOL * 1.001 + 1e-6
    # Independent check: the restricted power cells of the stored sites and weights, evaluated
    # again on the world-space surface, have the target masses.
    surf = cs.density.read_surface(plane, bpy.context.evaluated_depsgraph_get())
    mesh = cs.native.Mesh(surf.vertices, surf.triangles)
    try:
        area, total = mesh.measure()
        assert area == pytest.approx(24.0, rel=1e-9)
        m2 = mesh.rpd(d["positions"], d["weight"].astype(float))[0]
    finally:
        mesh.close()
    assert m2.sum() == pytest.approx(24.0, rel=1e-6)
    # float32 storage of positions/weights perturbs the cells very slightly
    assert np.max(np.abs(m2 - cap) / cap) <= 2 * TOL + 1e-4


def _halves_ratio(pts):
    x = point_data(pts)["positions"][:, 0]
    return np.sum(x < 0) / max(1, np.sum(x > 0))


def test_vertex_group_density_ratio_and_zero_region():
    obj, left = split_halves_object("Halves")
    vg = obj.vertex_groups.new(name="density")
    idx = np.arange(len(left))
    vg.add(idx[left].tolist(), 1.0, "REPLACE")
    vg.add(idx[~left].tolist(), 0.25, "REPLACE")
    rock = cube_object("Rock")
    pts = cs.scatter(obj, count=3000, density=("VERTEX_GROUP", "density"),
                     groups=[dict(instance=rock)], tolerance=TOL, seed=1)
    assert _halves_ratio(pts) == pytest.approx(4.0, rel=0.02)

    # Zero weight on the right half (here: unassigned vertices) receives no samples.
    vg2 = obj.vertex_groups.new(name="left_only")
    vg2.add(idx[left].tolist(), 1.0, "REPLACE")
    pts2 = cs.scatter(obj, count=1000, density=("VERTEX_GROUP", "left_only"),
                      groups=[dict(instance=rock)], tolerance=TOL, seed=2)
    x = point_data(pts2)["positions"][:, 0]
    assert len(x) == 1000
    assert x.max() <= 1e-6


@pytest.mark.parametrize("domain,data_type,channel", [
    ("POINT", "FLOAT_COLOR", "VALUE"),
    ("CORNER", "BYTE_COLOR", "VALUE"),
    ("CORNER", "FLOAT_COLOR", "G"),
])
def test_color_attribute_density_ratio(domain, data_type, channel):
    obj, left = split_halves_object("Halves")
    me = obj.data
    attr = me.color_attributes.new("paint", data_type, domain)
    if domain == "POINT":
        vert_left = left
    else:
        lv = np.empty(len(me.loops), np.int32)
        me.loops.foreach_get("vertex_index", lv)
        vert_left = left[lv]
    val = np.where(vert_left, 1.0, 0.25)
    rgba = np.zeros((len(val), 4), np.float32)
    if channel == "G":
        rgba[:, 0] = 1.0 - val        # red is the opposite: using it would invert the ratio
        rgba[:, 1] = val
    else:
        rgba[:, :3] = val[:, None]
    rgba[:, 3] = 1.0
    attr.data.foreach_set("color", rgba.ravel())
    rock = cube_object("Rock")
    pts = cs.scatter(obj, count=3000, density=("COLOR", "paint"), density_channel=channel,
                     groups=[dict(instance=rock)], tolerance=TOL, seed=4)
    assert _halves_ratio(pts) == pytest.approx(4.0, rel=0.02)


def test_invert_and_exponent_shape_density():
    raw = np.array([0.0, 0.25, 0.5, 1.0, 1.7, -0.2])
    assert np.allclose(cs.density.shape_density(raw), [0, 0.25, 0.5, 1, 1, 0])
    assert np.allclose(cs.density.shape_density(raw, invert=True), [1, 0.75, 0.5, 0, 0, 1])
    assert np.allclose(cs.density.shape_density(raw, exponent=2.0), [0, 0.0625, 0.25, 1, 1, 0])


def test_corner_colors_are_exact_per_corner():
    obj = grid_object("G", 3, 3, 0, 1, 0, 1)
    me = obj.data
    attr = me.color_attributes.new("c", "FLOAT_COLOR", "CORNER")
    rng = np.random.default_rng(0)
    vals = rng.random(len(me.loops)).astype(np.float32)
    rgba = np.zeros((len(vals), 4), np.float32)
    rgba[:, 0] = vals
    rgba[:, 3] = 1
    attr.data.foreach_set("color", rgba.ravel())
    surf = cs.density.read_surface(obj, bpy.context.evaluated_depsgraph_get(), "COLOR", "c", "R")
    me.calc_loop_triangles()
    loops = np.array([list(t.loops) for t in me.loop_triangles])
    # Each triangle corner carries its loop's value (the vertex is split where they differ).
    assert np.allclose(surf.density[surf.triangles], vals[loops], atol=1e-7)
    co = np.array([v.co[:] for v in me.vertices])
    verts = np.array([list(t.vertices) for t in me.loop_triangles])
    assert np.allclose(surf.vertices[surf.triangles], co[verts])


def test_rescatter_warm_start_keeps_object_and_ids():
    plane = grid_object("Ground", 10, 10, -1, 1, -1, 1)
    rock = cube_object("Rock")
    pts = cs.scatter(plane, count=200, groups=[dict(instance=rock)], tolerance=TOL)
    st = plane.capacity_scatter
    assert st.result == pts and pts.capacity_scatter.source == plane
    assert [g.instance_object for g in st.groups] == [rock]
    with bpy.context.temp_override(object=plane, active_object=plane):
        assert bpy.ops.capacity_scatter.scatter(warm=True) == {"FINISHED"}
    assert st.result == pts
    assert len(pts.data.vertices) == 200
    assert sorted(point_data(pts)["id"].tolist()) == list(range(200))
    # Changed counts: warm start adapts (keeps old samples, adds new ones).
    st.groups[0].count = 250
    with bpy.context.temp_override(object=plane, active_object=plane):
        assert bpy.ops.capacity_scatter.scatter(warm=True) == {"FINISHED"}
    assert len(st.result.data.vertices) == 250
    assert instances_by_object(st.result) == {"Rock": 250}
    assert len([o for o in bpy.data.objects if o.name.startswith("Ground_scatter")]) == 1
    # Replacing the result leaves no orphaned meshes or node trees behind.
    assert [m.name for m in bpy.data.meshes if m.name.startswith("Ground_scatter")] == \
        ["Ground_scatter"]
    assert [g.name for g in bpy.data.node_groups] == ["CapacityScatter Ground_scatter"]


def test_operator_from_panel_settings_total_mode():
    plane = grid_object("Ground", 10, 10, -1, 1, -1, 1)
    a, b = cube_object("A"), cube_object("B")
    st = plane.capacity_scatter
    st.count_mode = "TOTAL"
    st.count = 90
    st.tolerance = TOL
    for o, share in ((a, 2.0), (b, 1.0)):
        g = st.groups.add()
        g.name = o.name
        g.instance_object = o
        g.share = share
    with bpy.context.temp_override(object=plane, active_object=plane):
        assert bpy.ops.capacity_scatter.scatter() == {"FINISHED"}
    assert instances_by_object(st.result) == {"A": 60, "B": 30}


def test_display_modes_and_make_real():
    plane = grid_object("Ground", 6, 6, -1, 1, -1, 1)
    rock = cube_object("Rock")
    pts = cs.scatter(plane, count=25, groups=[dict(instance=rock)], tolerance=TOL)
    st = plane.capacity_scatter
    st.display = "POINTS"     # viewport (the background depsgraph) shows only the points
    assert instances_by_object(pts) == {}
    st.display = "BOUNDS"
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    assert sum(1 for i in dg.object_instances
               if i.is_instance and i.parent and i.parent.original == pts) == 25
    st.display = "FULL"
    assert instances_by_object(pts) == {"Rock": 25}
    n_before = len(bpy.data.objects)
    with bpy.context.temp_override(object=plane, active_object=plane):
        assert bpy.ops.capacity_scatter.make_real() == {"FINISHED"}
    real = bpy.data.collections["Ground_scatter_real"].objects
    assert len(real) == 25 and all(o.data == rock.data for o in real)
    assert "Ground_scatter" not in bpy.data.objects
    assert len(bpy.data.objects) == n_before - 1 + 25


def test_clear_removes_result():
    plane = grid_object("Ground", 6, 6, -1, 1, -1, 1)
    rock = cube_object("Rock")
    pts = cs.scatter(plane, count=10, groups=[dict(instance=rock)], tolerance=TOL)
    ng = pts.modifiers[0].node_group.name
    with bpy.context.temp_override(object=plane, active_object=plane):
        assert bpy.ops.capacity_scatter.clear() == {"FINISHED"}
    assert "Ground_scatter" not in bpy.data.objects
    assert ng not in bpy.data.node_groups
    assert plane.capacity_scatter.result is None
