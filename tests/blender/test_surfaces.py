"""Several surfaces scattered as one: exact shares across them, one result per surface that
follows its own surface (also through save/reload and Make Real), owned by the one scatter."""

import json
import os

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import (ADDON_DIR, TOL, cube_object, grid_object, instances_by_object, link,
                      run_blender, snapshot)
from test_scene import instance_matrices, stored_positions

CLI = os.path.join(ADDON_DIR, "capacity_scatter", "cli.py")


def two_surfaces():
    """Surfaces of world areas 1 (A, 1 x 1) and 3 (B, a 1 x 1 grid scaled 3 x in Y, turned
    and lifted), far enough apart that no cell reaches across."""
    a = grid_object("A", 6, 6, -0.5, 0.5, -0.5, 0.5)
    b = grid_object("B", 6, 6, -0.5, 0.5, -0.5, 0.5)
    b.location = (4.0, 1.0, 0.5)
    b.rotation_euler = (0.0, 0.0, 0.4)
    b.scale = (1.0, 3.0, 1.0)
    bpy.context.view_layer.update()
    return a, b


def _active(obj):
    return bpy.context.temp_override(object=obj, active_object=obj)


def test_counts_follow_the_areas_exactly_and_each_surface_gets_its_own_result():
    a, b = two_surfaces()
    rock = cube_object("Rock")
    pts = cs.scatter(a, count=400, groups=[dict(instance=rock)], tolerance=TOL, surfaces=[b])
    results = cs.api.results(a)
    assert results[0] == pts and len(results) == 2
    ra, rb = results
    assert ra.parent == a and rb.parent == b
    na, nb = len(ra.data.vertices), len(rb.data.vertices)
    assert na + nb == 400 and abs(na - 100) <= 1, (na, nb)
    assert instances_by_object(ra) == {"Rock": na} and instances_by_object(rb) == {"Rock": nb}
    # Every sample lies on its own surface (local coordinates inside the unit square, z = 0).
    for r in results:
        local = stored_positions(r)
        assert np.abs(local[:, :2]).max() <= 0.5 + 1e-6 and np.abs(local[:, 2]).max() < 1e-6
    # One scatter: the ids are unique over both results, the capacities equal.
    ids = np.concatenate([cs.instancing.read_points(r)["id"] for r in results])
    assert len(np.unique(ids)) == 400
    assert a.capacity_scatter.surfaces[0].object == b


def test_moving_one_surface_moves_only_its_instances_and_clear_removes_all():
    a, b = two_surfaces()
    rock = cube_object("Rock")
    before = set(snapshot()["objects"])
    cs.scatter(a, count=120, groups=[dict(instance=rock)], tolerance=TOL, surfaces=[b])
    ra, rb = cs.api.results(a)
    ma, mb = instance_matrices(ra), instance_matrices(rb)
    b.location.z += 2.0
    bpy.context.view_layer.update()
    assert np.allclose(instance_matrices(ra), ma, atol=1e-6)
    moved = instance_matrices(rb)
    assert np.allclose(moved[:, 2, 3], mb[:, 2, 3] + 2.0, atol=1e-5)
    assert np.allclose(moved[:, :2, 3], mb[:, :2, 3], atol=1e-5)
    # Re-scatter starts from both results (after the move): the layout stays put.
    local_b = stored_positions(rb)
    with _active(a):
        assert bpy.ops.capacity_scatter.scatter(warm=True) == {"FINISHED"}
    assert cs.api.results(a) == [ra, rb]
    assert np.median(np.linalg.norm(stored_positions(rb) - local_b, axis=1)) < 0.01
    with _active(rb):    # selecting a part's result edits its scatter
        assert cs.ownership.surface_object(bpy.context) == a
        assert bpy.ops.capacity_scatter.clear() == {"FINISHED"}
    assert set(snapshot()["objects"]) == before
    assert not [m for m in bpy.data.meshes if m.name.startswith("A_scatter")]
    assert not [g for g in bpy.data.node_groups if "A_scatter" in g.name]


def test_a_collection_of_surfaces_and_a_removed_surface_loses_its_result():
    a, b = two_surfaces()
    c = grid_object("C", 2, 2, 10.0, 11.0, 0.0, 1.0)
    rocks = bpy.data.collections.new("Rocks")
    bpy.context.scene.collection.children.link(rocks)
    for o in (b, c):
        rocks.objects.link(o)
    light = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    rocks.objects.link(light)            # not a mesh: not a surface
    cs.scatter(a, count=250, tolerance=TOL, surfaces=rocks)
    results = cs.api.results(a)
    assert [r.parent for r in results] == [a, b, c]
    counts = [len(r.data.vertices) for r in results]
    assert sum(counts) == 250 and abs(counts[0] - 50) <= 1 and abs(counts[2] - 50) <= 1
    assert a.capacity_scatter.surface_collection == rocks
    # A surface taken out of the collection: the next scatter removes its result.
    gone = results[2].name
    rocks.objects.unlink(c)
    with _active(a):
        assert bpy.ops.capacity_scatter.scatter() == {"FINISHED"}
    assert cs.api.results(a) == results[:2]
    assert bpy.data.objects.get(gone) is None


def test_a_copied_part_result_or_scatter_owns_nothing():
    a, b = two_surfaces()
    cs.scatter(a, count=60, tolerance=TOL, surfaces=[b])
    ra, rb = cs.api.results(a)
    copy_result = rb.copy()
    link(copy_result)
    copy_owner = a.copy()
    link(copy_owner)
    assert cs.ownership.surface_object_of(copy_result) is None
    assert cs.api.results(copy_owner) == []
    with _active(copy_owner):
        assert not bpy.ops.capacity_scatter.clear.poll()
    assert cs.api.results(a) == [ra, rb]


@pytest.mark.parametrize("bad, message", [
    (lambda: [bpy.data.objects.new("Empty", None)], "not a mesh"),
    (lambda: [cs.api.results(bpy.data.objects["A"])[0]], "is a scatter result"),
    (lambda: [bpy.data.collections.new("X"), bpy.data.collections.new("Y")], "one collection"),
])
def test_bad_surfaces_are_refused_and_change_nothing(bad, message):
    a, b = two_surfaces()
    cs.scatter(a, count=30, tolerance=TOL)
    surfaces = bad()
    for o in surfaces:
        if isinstance(o, bpy.types.Object) and not o.users_collection:
            link(o)
    before = snapshot()
    with pytest.raises(cs.ScatterError, match=message):
        cs.scatter(a, count=30, tolerance=TOL, surfaces=surfaces)
    assert snapshot() == before


REOPEN = r'''
import json, sys
sys.path.insert(0, %(addon)r)
import bpy
import capacity_scatter
capacity_scatter.register()
a, b = bpy.data.objects["A"], bpy.data.objects["B"]
b.location.z += 3.0
bpy.context.view_layer.update()
dg = bpy.context.evaluated_depsgraph_get()
res = capacity_scatter.api.results(a)
z = {r.name: sorted(round(i.matrix_world.translation.z, 5) for i in dg.object_instances
                    if i.is_instance and i.parent is not None and i.parent.original == r)
     for r in res}
print("RESULT " + json.dumps(dict(results=[r.name for r in res], z=z)))
'''


def test_parts_made_by_the_cli_survive_save_reload_and_make_real(tmp_path):
    a, b = two_surfaces()
    rock = cube_object("Rock")
    blend, out = tmp_path / "scene.blend", tmp_path / "out.blend"
    assert bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True) == {"FINISHED"}
    proc = run_blender([str(blend), "-P", CLI, "--", "--object", "A", "--surface", "B",
                        "--count", "40", "--group", "Rock", "--tolerance", "1e-3",
                        "--output", str(out)])
    assert proc.returncode == 0, proc.stderr[-2000:]
    script = tmp_path / "reopen.py"
    script.write_text(REOPEN % dict(addon=ADDON_DIR))
    proc = run_blender([str(out), "-P", str(script)])
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert proc.returncode == 0 and line, proc.stderr[-2000:]
    info = json.loads(line[-1][len("RESULT "):])
    names = ["A_scatter", "A_scatter_B"]
    assert info["results"] == names
    assert set(info["z"][names[0]]) == {0.0}
    assert set(info["z"][names[1]]) == {3.5}
    assert len(info["z"][names[0]]) + len(info["z"][names[1]]) == 40
    # Make Real after moving B: real objects where each surface now is.
    cs.scatter(a, count=40, groups=[dict(instance=rock)], tolerance=TOL, surfaces=[b])
    b.location.z = -1.0
    bpy.context.view_layer.update()
    with _active(a):
        assert bpy.ops.capacity_scatter.make_real() == {"FINISHED"}
    za = [o.matrix_world.translation.z for o in bpy.data.collections[names[0] + "_real"].objects]
    zb = [o.matrix_world.translation.z for o in bpy.data.collections[names[1] + "_real"].objects]
    assert len(za) + len(zb) == 40 and za and zb
    assert np.allclose(za, 0.0, atol=1e-5) and np.allclose(zb, -1.0, atol=1e-5)
    assert cs.api.results(a) == []
