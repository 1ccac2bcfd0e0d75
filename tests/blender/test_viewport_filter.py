"""Viewport settings of a big result: display percentage and camera culling (viewport.py).
Viewport counts come from the background depsgraph (a viewport one), render counts from a
render with a stand-in engine that counts the instances of its render depsgraph."""

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object, point_data
from test_surfaces import two_surfaces


class CountingEngine(bpy.types.RenderEngine):
    """Renders nothing; records which points each object instance of the render stands on."""
    bl_idname = "CAPSCATTER_TEST_COUNTING"
    bl_label = "Counting"
    seen = []

    def render(self, depsgraph):
        type(self).seen = _instances(depsgraph)


@pytest.fixture
def counting_engine():
    scene = bpy.context.scene
    engine, size = scene.render.engine, (scene.render.resolution_x, scene.render.resolution_y)
    bpy.utils.register_class(CountingEngine)
    yield CountingEngine
    scene.render.engine = engine
    scene.render.resolution_x, scene.render.resolution_y = size
    bpy.utils.unregister_class(CountingEngine)


def _instances(depsgraph):
    """(instanced object name, world position) of every instance a result makes."""
    return [(i.object.original.name, tuple(i.matrix_world.translation))
            for i in depsgraph.object_instances
            if i.is_instance and i.parent is not None
            and i.parent.original.name.endswith("_scatter")]


def viewport_instances():
    bpy.context.view_layer.update()
    return _instances(bpy.context.evaluated_depsgraph_get())


def render_instances(engine):
    scene = bpy.context.scene
    scene.render.engine = engine.bl_idname
    engine.seen = None
    bpy.ops.render.render()
    assert engine.seen is not None, "the stand-in engine did not render"
    return engine.seen


def shown_samples(instances, positions):
    """Indices of the samples the instances stand on (each instance on one sample)."""
    if not instances:
        return set()
    at = np.array([p for _, p in instances])
    d = np.linalg.norm(at[:, None, :] - positions[None, :, :], axis=2)
    assert np.all(d.min(1) < 1e-4)
    return set(d.argmin(1).tolist())


def scene_with(counts, **viewport):
    plane = grid_object("Ground", 8, 8, -2, 2, -1, 1)
    rocks = [cube_object("Rock%d" % k) for k in range(len(counts))]
    pts = cs.scatter(plane, groups=[dict(instance=r, count=c) for r, c in zip(rocks, counts)],
                     seed=4, tolerance=TOL, **viewport)
    return plane, pts


def add_camera(perspective=True):
    data = bpy.data.cameras.new("Cam")
    if not perspective:
        data.type = "ORTHO"
        data.ortho_scale = 2.0
    camera = bpy.data.objects.new("Cam", data)
    scene = bpy.context.scene
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y = 16, 9   # small, the default's aspect
    return camera


def test_display_percentage_thins_the_viewport_only(counting_engine):
    add_camera()
    counts = [120, 40]
    plane, pts = scene_with(counts, display_percentage=10.0)
    d = point_data(pts)
    inst = viewport_instances()
    for k, n in enumerate(counts):
        got = sum(1 for name, _ in inst if name == "Rock%d" % k)
        assert got == cs.viewport.shown_count(n, 10.0) == round(n / 10)
    ten = shown_samples(inst, d["positions"])
    assert len(render_instances(counting_engine)) == sum(counts)   # renders show them all
    st = plane.capacity_scatter
    st.display_percentage = 50.0
    fifty = shown_samples(viewport_instances(), d["positions"])
    assert len(fifty) == 80 and ten < fifty
    st.display_percentage = 10.0
    assert shown_samples(viewport_instances(), d["positions"]) == ten   # the same ones
    st.display_percentage = 100.0
    assert len(viewport_instances()) == sum(counts)


def expected_in_view(camera, positions, margin):
    """The samples in the camera's view widened by ``margin`` of its size on each side, and
    those within 1e-4 of its border (either answer is right there)."""
    scene = bpy.context.scene
    ndc = np.array([tuple(world_to_camera_view(scene, camera, Vector(p))) for p in positions])
    lo, hi = -margin, 1.0 + margin
    inside = (ndc[:, 2] > 0) & np.all((ndc[:, :2] >= lo) & (ndc[:, :2] <= hi), axis=1)
    border = np.any(np.abs(np.c_[ndc[:, :2] - lo, ndc[:, :2] - hi]) < 1e-4, axis=1)
    return set(np.nonzero(inside & ~border)[0].tolist()), set(np.nonzero(border)[0].tolist())


@pytest.mark.parametrize("perspective", [True, False])
def test_camera_culling_keeps_the_view_and_its_margin(counting_engine, perspective):
    camera = add_camera(perspective)
    camera.location = (1.2, 0.3, 3.0)         # looking down -Z at the right part of the ground
    camera.rotation_euler = (0.2, 0.0, 0.3)
    margin = 0.1
    plane, pts = scene_with([200], camera_culling="VIEWPORT", camera_margin=margin)
    positions = point_data(pts)["positions"]
    keep, border = expected_in_view(camera, positions, margin)
    assert 20 < len(keep) < 180, "the view should cut the ground"
    got = shown_samples(viewport_instances(), positions)
    assert keep <= got and got - keep <= border
    assert len(render_instances(counting_engine)) == 200   # VIEWPORT: renders show them all
    camera.location.x -= 1.5                   # followed live
    bpy.context.view_layer.update()            # (camera.matrix_world too)
    keep, border = expected_in_view(camera, positions, margin)
    got = shown_samples(viewport_instances(), positions)
    assert keep <= got and got - keep <= border
    plane.capacity_scatter.camera_culling = "ALWAYS"
    rendered = shown_samples(render_instances(counting_engine), positions)
    assert keep <= rendered and rendered - keep <= border


def test_camera_culling_needs_a_camera():
    plane = grid_object("Ground", 2, 2, -1, 1, -1, 1)
    bpy.context.scene.camera = None
    with pytest.raises(cs.ScatterError, match="camera culling needs a scene camera"):
        cs.scatter(plane, count=10, camera_culling="VIEWPORT", tolerance=TOL)
    assert "Ground_scatter" not in bpy.data.objects


def _instances_of(result):
    """World positions of the instances ``result`` makes, in the viewport."""
    bpy.context.view_layer.update()
    return [(i.object.original.name, tuple(i.matrix_world.translation))
            for i in bpy.context.evaluated_depsgraph_get().object_instances
            if i.is_instance and i.parent is not None and i.parent.original == result]


def test_several_surfaces_share_the_percentage_and_cull_each_in_its_own_frame():
    a, b = two_surfaces()
    rock = cube_object("Rock")
    cs.scatter(a, count=150, groups=[dict(instance=rock)], seed=4, tolerance=TOL,
               surfaces=[b], display_percentage=10.0)
    results = cs.api.results(a)
    assert len(results) == 2
    # One ranking over both surfaces: round(n / 10) of the group's 150 shown in all.
    ranks = np.sort(np.concatenate([point_data(r)["display_rank"] for r in results]))
    assert np.allclose(ranks, (np.arange(150) + 0.5) / 150, atol=1e-6)
    assert sum(len(_instances_of(r)) for r in results) == 15
    # Culling by a camera over B: B's result culled in B's frame, none of A's in view.
    camera = add_camera()
    camera.location = (4.2, 1.5, 2.5)
    camera.rotation_euler = (0.0, 0.0, 0.4)
    bpy.context.view_layer.update()            # camera.matrix_world
    st = a.capacity_scatter
    st.display_percentage = 100.0
    st.camera_culling = "VIEWPORT"
    margin = st.camera_margin
    positions = point_data(results[1])["positions"]
    keep, border = expected_in_view(camera, positions, margin)
    assert 10 < len(keep) < len(positions), "the view should cut B"
    got = shown_samples(_instances_of(results[1]), positions)
    assert keep <= got and got - keep <= border
    assert _instances_of(results[0]) == []
