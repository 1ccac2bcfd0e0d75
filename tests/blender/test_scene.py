"""The result in the scene: mirrored and scaled surfaces, hidden and excluded surfaces, a result
that lives in its surface's local space (follows it, keeps precision far from the origin,
survives save/reload, Make Real and Re-scatter)."""

import json

import bmesh
import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import (ADDON_DIR, TOL, cube_object, grid_object, instances_by_object, link,
                      point_data, run_blender, snapshot)
from test_scatter import _world_bvh


def sphere_object(name, radius=1.0):
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=24, v_segments=12, radius=radius)
    bm.to_mesh(me)
    bm.free()
    return link(bpy.data.objects.new(name, me))


def instance_matrices(point_obj):
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    return np.array([np.array(i.matrix_world) for i in dg.object_instances
                     if i.is_instance and i.parent is not None
                     and i.parent.original == point_obj])


def stored_positions(point_obj):
    """The point object's vertex coordinates as stored (its local space)."""
    co = np.empty(3 * len(point_obj.data.vertices), np.float32)
    point_obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def world_normals(obj, local_normals):
    """A local normal n maps to the world normal M^-T n."""
    n = local_normals @ np.linalg.inv(np.array(obj.matrix_world)[:3, :3])
    return n / np.linalg.norm(n, axis=1)[:, None]


def assert_upright(mats, normals):
    """Instances are rotations times their own uniform scale (not stretched, sheared or
    mirrored by the surface's transform) with their Z axis along the given world normals."""
    lin = mats[:, :3, :3]
    assert np.all(np.linalg.det(lin) > 0.0)
    scale = np.linalg.norm(lin[:, :, 2], axis=1)
    gram = np.einsum("nki,nkj->nij", lin, lin) / (scale ** 2)[:, None, None]
    assert np.allclose(gram, np.eye(3), atol=1e-4)
    z = lin[:, :, 2] / scale[:, None]
    assert np.min(np.sum(z * normals, axis=1)) > 0.999


@pytest.mark.parametrize("scale", [(-1.5, 1.0, 1.0), (1.0, 1.0, -1.0), (2.0, 0.5, 1.0)])
def test_mirrored_and_scaled_surface_normals_point_out_and_instances_stand_up(scale):
    ball = sphere_object("Ball")
    ball.location = (2.0, 1.0, 0.5)
    ball.rotation_euler = (0.4, -0.3, 0.2)
    ball.scale = scale
    rock = cube_object("Rock")
    pts = cs.scatter(ball, count=150, groups=[dict(instance=rock, random_spin=0.3)],
                     tolerance=TOL, seed=1)
    bpy.context.view_layer.update()
    d = point_data(pts)
    n = world_normals(ball, d["sample_normal"].astype(np.float64))
    centre = np.array(ball.matrix_world.translation)
    # The surface is an ellipsoid around its origin: outward normals point away from it.
    assert np.min(np.sum(n * (d["positions"] - centre), axis=1)) > 0.0
    mats = instance_matrices(pts)
    assert len(mats) == 150
    # One instance per sample, at the sample (order-independent match by position).
    order = np.lexsort(d["positions"].T)
    iorder = np.lexsort(mats[:, :3, 3].T)
    assert np.allclose(mats[iorder, :3, 3], d["positions"][order], atol=1e-4)
    assert_upright(mats[iorder], n[order])
    # An instancing setting rebuilds the node tree: it still compensates the transform.
    ball.capacity_scatter.groups[0].random_spin = 0.6
    mats = instance_matrices(pts)
    assert_upright(mats[np.lexsort(mats[:, :3, 3].T)], n[order])


def _wavy_grid(name):
    obj = grid_object(name, 8, 8, -1, 1, -1, 1)
    obj.modifiers.new("Subdiv", "SUBSURF").levels = 2
    wave = obj.modifiers.new("Wave", "WAVE")
    wave.height = 0.4
    wave.width = 1.0
    wave.narrowness = 1.0
    obj.location = (0.5, -0.5, 1.0)
    return obj


def _hide_in_viewport(obj):
    obj.hide_viewport = True


def _stash(obj):
    """Move obj into a new collection "Stash" of the scene."""
    coll = bpy.data.collections.new("Stash")
    bpy.context.scene.collection.children.link(coll)
    for c in list(obj.users_collection):
        c.objects.unlink(obj)
    coll.objects.link(obj)
    return coll


def _exclude_collection(obj):
    _stash(obj)
    bpy.context.view_layer.layer_collection.children["Stash"].exclude = True


def _hide_collection(obj):
    _stash(obj).hide_viewport = True


@pytest.mark.parametrize("hide", [_hide_in_viewport, _exclude_collection, _hide_collection])
def test_hidden_surface_is_sampled_with_its_modifiers_and_the_result_is_visible(hide):
    ground = _wavy_grid("Ground")
    bvh = _world_bvh(ground)[0]             # while it is still visible
    rock = cube_object("Rock")
    hide(ground)
    bpy.context.view_layer.update()
    before = set(snapshot()["objects"])
    pts = cs.scatter(ground, count=200, groups=[dict(instance=rock)], tolerance=TOL)
    # Nothing but the result was added (the evaluation helper is gone).
    assert set(snapshot()["objects"]) == before | {pts.name}
    assert not [m for m in bpy.data.meshes if m.name.startswith(".capacity_scatter")]
    d = point_data(pts)
    dist = np.array([bvh.find_nearest(p)[3] for p in d["positions"]])
    assert dist.max() < 1e-4
    assert pts.visible_get()
    assert "Stash" not in [c.name for c in pts.users_collection]
    assert instances_by_object(pts) == {"Rock": 200}


def test_result_follows_its_surface_and_re_scatter_reads_it_back():
    ground = grid_object("Ground", 10, 10, -1, 1, -1, 1)
    ground.location = (1.0, 2.0, 0.0)
    rock = cube_object("Rock")
    pts = cs.scatter(ground, count=120, groups=[dict(instance=rock)], tolerance=TOL, seed=2)
    local = stored_positions(pts)
    ground.location = (-3.0, 4.0, 2.5)
    ground.rotation_euler = (0.0, 0.0, 0.7)
    bpy.context.view_layer.update()
    d = point_data(pts)
    m = np.array(ground.matrix_world)
    assert np.allclose(d["positions"], local @ m[:3, :3].T + m[:3, 3], atol=1e-5)
    mats = instance_matrices(pts)
    assert np.allclose(np.sort(mats[:, 2, 3]), 2.5, atol=1e-5)     # on the moved plane
    assert_upright(mats, np.tile([0.0, 0.0, 1.0], (len(mats), 1)))
    # Re-scatter starts from the stored samples: the converged layout stays where it was.
    with bpy.context.temp_override(object=ground, active_object=ground):
        assert bpy.ops.capacity_scatter.scatter(warm=True) == {"FINISHED"}
    moved = np.linalg.norm(stored_positions(pts) - local, axis=1)
    spacing = np.sqrt(4.0 / 120)
    assert np.median(moved) < 0.05 * spacing


def test_far_from_the_origin_keeps_precision():
    ground = grid_object("Ground", 4, 4, -1, 1, -1, 1)
    ground.location = (1e7, -1e7, 3.0)
    rock = cube_object("Rock")
    pts = cs.scatter(ground, count=200, groups=[dict(instance=rock)], tolerance=TOL, seed=3)
    d = point_data(pts)
    local = stored_positions(pts)
    assert len(np.unique(local, axis=0)) == 200
    assert np.abs(local[:, 2]).max() == 0.0
    assert np.abs(local[:, :2]).max() <= 1.0
    # The achieved cells, evaluated again from the stored (local) samples, hit their targets.
    surf = cs.density.read_surface(ground, bpy.context.evaluated_depsgraph_get())
    mesh = cs.native.Mesh(surf.vertices, surf.triangles)
    try:
        masses = mesh.rpd(surf.frame_points(local), d["weight"].astype(float))[0]
    finally:
        mesh.close()
    cap = d["capacity"].astype(float)
    assert np.max(np.abs(masses - cap) / cap) <= 2 * TOL + 1e-4


REOPEN = r'''
import json, sys
sys.path.insert(0, %(addon)r)
import bpy, numpy as np
import capacity_scatter
capacity_scatter.register()
ground, pts = bpy.data.objects["Ground"], bpy.data.objects["Ground_scatter"]
ground.location.z += 3.0
bpy.context.view_layer.update()
dg = bpy.context.evaluated_depsgraph_get()
z = [i.matrix_world.translation.z for i in dg.object_instances
     if i.is_instance and i.parent is not None and i.parent.original == pts]
print("RESULT " + json.dumps(dict(parent=pts.parent.name if pts.parent else None, n=len(z),
                                  zmin=min(z), zmax=max(z))))
'''


def test_result_survives_save_reload_and_make_real(tmp_path):
    ground = grid_object("Ground", 6, 6, -1, 1, -1, 1)
    ground.location = (0.0, 0.0, 1.0)
    ground.scale = (3.0, 1.0, 1.0)
    rock = cube_object("Rock")
    pts = cs.scatter(ground, count=40, groups=[dict(instance=rock)], tolerance=TOL)
    blend = tmp_path / "scene.blend"
    assert bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True) == {"FINISHED"}
    script = tmp_path / "reopen.py"
    script.write_text(REOPEN % dict(addon=ADDON_DIR))
    proc = run_blender([str(blend), "-P", str(script)])
    line = [l for l in proc.stdout.splitlines() if l.startswith("RESULT ")]
    assert proc.returncode == 0 and line, proc.stderr[-2000:]
    info = json.loads(line[-1][len("RESULT "):])
    assert info["parent"] == "Ground" and info["n"] == 40
    assert info["zmin"] == pytest.approx(4.0, abs=1e-5)
    assert info["zmax"] == pytest.approx(4.0, abs=1e-5)
    # Make Real after moving the surface: real objects on the moved surface, upright, unscaled.
    ground.location = (5.0, 0.0, -2.0)
    bpy.context.view_layer.update()
    with bpy.context.temp_override(object=ground, active_object=ground):
        assert bpy.ops.capacity_scatter.make_real() == {"FINISHED"}
    real = list(bpy.data.collections["Ground_scatter_real"].objects)
    assert len(real) == 40
    mats = np.array([np.array(o.matrix_world) for o in real])
    assert np.allclose(mats[:, 2, 3], -2.0, atol=1e-5)
    assert_upright(mats, np.tile([0.0, 0.0, 1.0], (40, 1)))
