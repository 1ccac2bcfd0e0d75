"""Input that used to give a wrong result silently: a clear error and the scene unchanged; and
one result per source, replaced by each call."""

import bpy
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object, instances_by_object, run_blender, snapshot
from test_errors import _expect_error, scene  # noqa: F401 (scene is a fixture)
from test_large_and_cli import CLI, _scene_file


def test_instances_without_geometry_are_rejected(scene):
    plane, rock = scene
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    bpy.context.scene.collection.objects.link(cam)
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    bpy.context.scene.collection.objects.link(lamp)
    empty = bpy.data.objects.new("Empty", None)
    bpy.context.scene.collection.objects.link(empty)
    for obj, kind in ((cam, "camera"), (lamp, "light"), (empty, "empty")):
        _expect_error("'%s' is a %s, which has no geometry to instance" % (obj.name, kind),
                      plane, count=10, groups=[dict(instance=obj)])
    props = bpy.data.collections.new("Props")
    bpy.context.scene.collection.children.link(props)
    props.objects.link(cube_object("Crate"))
    props.objects.link(cam)
    _expect_error("collection 'Props' holds 'Cam', a camera, which has no geometry", plane,
                  count=10, groups=[dict(instance=props)])


def test_instance_collection_holding_the_surface_or_the_result_is_rejected(scene):
    plane, rock = scene
    # The scene's default layout: everything in "Collection", the result lands there too.
    coll = bpy.data.collections.new("Collection")
    bpy.context.scene.collection.children.link(coll)
    for obj in (plane, rock, plane.capacity_scatter.result):
        bpy.context.scene.collection.objects.unlink(obj)
        coll.objects.link(obj)
    _expect_error("collection 'Collection' holds the surface 'Ground'", plane, count=10,
                  groups=[dict(instance=coll)])
    other = grid_object("Other", 4, 4, -1, 1, -1, 1)
    outer = bpy.data.collections.new("Outer")
    bpy.context.scene.collection.children.link(outer)
    outer.children.link(coll)
    bpy.context.scene.collection.children.unlink(coll)
    # Scattering 'Outer' on Other with the result going to Collection, inside Outer.
    _expect_error("collection 'Outer' would hold the result", other, count=10,
                  groups=[dict(instance=outer)], collection=coll)
    # The same instances with the result elsewhere are fine.
    pts = cs.scatter(other, count=10, groups=[dict(instance=outer)], tolerance=TOL)
    assert pts.users_collection[0] == bpy.context.scene.collection


def test_out_of_range_placement_is_rejected(scene):
    plane, rock = scene
    _expect_error("scale", plane, count=10, groups=[dict(instance=rock, scale=-1.0)])
    _expect_error("scale", plane, count=10, groups=[dict(instance=rock, scale=(-1.0, 2.0))])
    _expect_error("scale", plane, count=10, groups=[dict(instance=rock, scale=0.0)])
    _expect_error("random_spin", plane, count=10, groups=[dict(instance=rock, random_spin=5)])


def test_result_collection_must_be_in_the_scene(scene):
    plane, rock = scene
    loose = bpy.data.collections.new("Loose")
    _expect_error("collection 'Loose' is not in the scene", plane, count=10,
                  groups=[dict(instance=rock)], collection=loose)


def test_each_call_replaces_the_sources_result(scene):
    plane, rock = scene
    first = plane.capacity_scatter.result
    for count in (30, 40):
        pts = cs.scatter(plane, count=count, groups=[dict(instance=rock)], tolerance=TOL)
        assert pts == first
        assert len(pts.data.vertices) == count
    assert [o.name for o in bpy.data.objects if "_scatter" in o.name] == ["Ground_scatter"]
    assert instances_by_object(first) == {"Rock": 40}


def test_cli_rejects_negative_scale_and_an_output_that_is_not_a_blend(tmp_path):
    blend = _scene_file(tmp_path)
    for args, message in [
        (["--scale", "-1", "2", "--output", str(tmp_path / "out.blend")], "scale"),
        (["--output", str(tmp_path / "name")], "--output must be a .blend file"),
    ]:
        proc = run_blender([str(blend), "-P", CLI, "--", "--object", "Ground", "--count", "20",
                            "--group", "RockA"] + args)
        assert proc.returncode == 2, (args, proc.stderr[-1000:])
        assert message in proc.stderr, (args, proc.stderr[-1000:])
        assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.blend"]


def test_a_result_blender_would_not_show_is_an_error_and_the_old_one_stays(scene,
                                                                         monkeypatch):
    """The count of evaluated instances is the last check: here the pre-check that names a
    collection holding the result is switched off, and the dependency cycle it prevents (no
    instances at all) is caught after the node tree is built."""
    plane, rock = scene
    res = plane.capacity_scatter.result
    coll = bpy.data.collections.new("Everything")
    bpy.context.scene.collection.children.link(coll)
    coll.objects.link(rock)
    coll.objects.link(res)
    monkeypatch.setattr(cs.instancing, "instance_problem", lambda *args: None)
    before = snapshot()
    with pytest.raises(cs.ScatterError, match="would show 0 instances for 30 samples"):
        cs.scatter(plane, count=30, groups=[dict(instance=coll)], tolerance=TOL)
    assert snapshot() == before
    assert len(res.data.vertices) == 20
    assert instances_by_object(res) == {"Rock": 20}
