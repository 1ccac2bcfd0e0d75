"""Bad input and cancel: a clear ScatterError and nothing in the scene changed."""

import threading

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object, mesh_object, snapshot


def _expect_error(pattern, obj, **kw):
    kw.setdefault("tolerance", TOL)
    before = snapshot()
    with pytest.raises(cs.ScatterError, match=pattern):
        cs.scatter(obj, **kw)
    assert snapshot() == before


@pytest.fixture
def scene():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)
    rock = cube_object("Rock")
    # An existing result must survive failed calls untouched too.
    cs.scatter(plane, count=20, groups=[dict(instance=rock)], tolerance=TOL)
    return plane, rock


def test_non_mesh_object(scene):
    plane, rock = scene
    empty = bpy.data.objects.new("Empty", None)
    bpy.context.scene.collection.objects.link(empty)
    _expect_error("not a mesh", empty, count=10, groups=[dict(instance=rock)])
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    bpy.context.scene.collection.objects.link(cam)
    _expect_error("not a mesh", cam, count=10, groups=[dict(instance=rock)])
    _expect_error("no object", None, count=10)


def test_empty_mesh(scene):
    plane, rock = scene
    obj = mesh_object("Nothing", [], [])
    _expect_error("empty mesh", obj, count=10, groups=[dict(instance=rock)])
    edges_only = bpy.data.meshes.new("Wire")
    edges_only.from_pydata([(0, 0, 0), (1, 0, 0)], [(0, 1)], [])
    wire = bpy.data.objects.new("Wire", edges_only)
    bpy.context.scene.collection.objects.link(wire)
    _expect_error("no faces", wire, count=10, groups=[dict(instance=rock)])


def test_zero_area(scene):
    plane, rock = scene
    obj = mesh_object("Flat", [(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)], [(0, 1, 2, 3)])
    _expect_error("zero surface area", obj, count=10, groups=[dict(instance=rock)])
    squashed = grid_object("Squashed", 2, 2, -1, 1, -1, 1)
    squashed.scale = (1.0, 0.0, 1.0)
    _expect_error("zero surface area", squashed, count=10, groups=[dict(instance=rock)])


def test_zero_density_everywhere(scene):
    plane, rock = scene
    vg = plane.vertex_groups.new(name="zero")
    vg.add(list(range(len(plane.data.vertices))), 0.0, "REPLACE")
    plane.vertex_groups.new(name="unassigned")
    attr = plane.data.color_attributes.new("black", "BYTE_COLOR", "POINT")
    attr.data.foreach_set("color", np.tile([0, 0, 0, 1], len(attr.data)).astype(np.float32))
    for density in (("VERTEX_GROUP", "zero"), ("VERTEX_GROUP", "unassigned"),
                    ("COLOR", "black")):
        _expect_error("zero everywhere", plane, count=10, density=density,
                      groups=[dict(instance=rock)])
    _expect_error("zero everywhere", plane, count=10, density=("VERTEX_GROUP", "zero"),
                  density_invert=False, groups=[dict(instance=rock)])
    _expect_error("no vertex group 'missing'", plane, count=10,
                  density=("VERTEX_GROUP", "missing"), groups=[dict(instance=rock)])
    _expect_error("no color attribute 'missing'", plane, count=10,
                  density=("COLOR", "missing"), groups=[dict(instance=rock)])
    _expect_error("density", plane, count=10, density="weights", groups=[dict(instance=rock)])


def test_empty_group(scene):
    plane, rock = scene
    _expect_error("empty", plane, groups=[dict(instance=rock, count=10),
                                          dict(instance=rock, count=0)])
    coll = bpy.data.collections.new("NoObjects")
    bpy.context.scene.collection.children.link(coll)
    _expect_error("collection 'NoObjects' is empty", plane, count=10,
                  groups=[dict(instance=coll)])
    _expect_error("groups is empty", plane, count=10, groups=[])
    # share rounding to zero samples
    _expect_error("empty", plane, count=3, groups=[dict(instance=rock, share=100.0),
                                                   dict(instance=rock, share=0.001)])


def test_counts_do_not_add_up(scene):
    plane, rock = scene
    _expect_error("do not add up", plane, count=100,
                  groups=[dict(instance=rock, count=30), dict(instance=rock, count=30)])
    _expect_error("do not add up", plane, count=10,
                  groups=[dict(instance=rock, count=10), dict(instance=rock)])
    _expect_error("no count", plane, groups=[dict(instance=rock)])
    _expect_error(r"count must be an integer in \[1,", plane, count=0, groups=[dict(instance=rock)])


def test_missing_instance_object(scene):
    plane, rock = scene
    _expect_error("no object or collection to instance", plane, count=10,
                  groups=[dict(instance=None)])
    _expect_error("'Ghost' is neither an object nor a collection", plane, count=10,
                  groups=[dict(instance="Ghost")])
    gone = cube_object("Gone")
    bpy.data.objects.remove(gone)
    _expect_error("removed", plane, count=10, groups=[dict(instance=gone)])
    _expect_error("unknown keys", plane, count=10, groups=[dict(instance=rock, colour=1)])
    _expect_error("capacity must be a number > 0", plane, count=10,
                  groups=[dict(instance=rock, capacity=0.0)])


def test_operator_reports_error_and_changes_nothing(scene):
    plane, rock = scene
    st = plane.capacity_scatter
    st.groups[0].instance_object = None
    before = snapshot()
    with bpy.context.temp_override(object=plane, active_object=plane):
        # In background mode an operator's error report is raised as RuntimeError.
        with pytest.raises(RuntimeError, match="no object or collection to instance"):
            bpy.ops.capacity_scatter.scatter(warm=True)
    assert snapshot() == before


def test_cancel_from_progress_callback(scene):
    plane, rock = scene
    calls = []

    def progress(phase, fraction):
        calls.append((phase, fraction))
        return True  # cancel at the first report

    before = snapshot()
    with pytest.raises(cs.ScatterCancelled):
        cs.scatter(plane, count=500, groups=[dict(instance=rock)], tolerance=TOL,
                   progress=progress)
    assert calls, "the sampler never reported progress"
    assert snapshot() == before


def test_cancel_worker_thread_like_the_modal_operator(scene):
    """The modal operator's path: job.run in a thread, cancel_requested set from outside."""
    plane, rock = scene
    st = plane.capacity_scatter
    st.groups[0].count = 800
    st.count_mode = "PER_GROUP"
    before = snapshot()
    job = cs.operators.job_from_settings(bpy.context, plane, warm=False)
    started = threading.Event()
    release = threading.Event()

    def progress(phase, fraction):
        started.set()
        release.wait()   # hold the sampler here until the main thread asked to cancel
        return False

    worker = threading.Thread(target=job.run, args=(progress,))
    worker.start()
    assert started.wait(120), "the sampler never reported progress"
    job.cancel_requested = True
    release.set()
    worker.join()
    assert job.cancelled and job.result is None
    with pytest.raises(cs.ScatterCancelled):
        job.apply()
    assert snapshot() == before


def test_cancel_event_from_another_thread(scene):
    plane, rock = scene
    cancel = threading.Event()
    seen = []

    def progress(phase, fraction):
        seen.append(phase)
        cancel.set()     # stands in for another thread setting the event mid-run
        return False

    before = snapshot()
    with pytest.raises(cs.ScatterCancelled):
        cs.scatter(plane, count=500, groups=[dict(instance=rock)], tolerance=TOL,
                   progress=progress, cancel_event=cancel)
    assert seen
    assert snapshot() == before
