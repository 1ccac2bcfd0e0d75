"""One job per source, and objects deleted while the sampler runs (background; the modal
operator in a window: test_modal.py, job_session.py)."""

import bpy
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object, snapshot


@pytest.fixture
def scene():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)
    rock = cube_object("Rock")
    st = plane.capacity_scatter
    st.count = 80
    st.tolerance = TOL
    g = st.groups.add()
    g.name = "rock"
    g.instance_object = rock
    return plane, rock


def _op(obj, **kw):
    with bpy.context.temp_override(object=obj, active_object=obj):
        return bpy.ops.capacity_scatter.scatter(**kw)


def test_one_job_per_source(scene):
    """While one job holds the source (as the modal Scatter does while its worker runs), a second
    Scatter, an API call or a second job is refused and nothing is stacked."""
    plane, rock = scene
    first = cs.operators.job_from_settings(bpy.context, plane, warm=False)
    first.claim()
    try:
        before = snapshot()
        with pytest.raises(RuntimeError, match="being scattered already"):
            _op(plane)
        with pytest.raises(cs.ScatterError, match="being scattered already"):
            cs.scatter(plane, count=10, groups=[dict(instance=rock)])
        with pytest.raises(cs.ScatterError, match="being scattered already"):
            cs.operators.job_from_settings(bpy.context, plane, warm=False)
        assert snapshot() == before
        # Another source is free.
        other = grid_object("Other", 4, 4, 2, 3, 2, 3)
        assert cs.scatter(other, count=10, tolerance=TOL) is not None
        first.run()
        cs.operators.finish_job(first)
    finally:
        first.release()
    assert [o.name for o in bpy.data.objects if o.name.startswith("Ground_scatter")] == \
        ["Ground_scatter"]
    assert _op(plane) == {"FINISHED"}       # released: the source is free again
    assert [o.name for o in bpy.data.objects if o.name.startswith("Ground_scatter")] == \
        ["Ground_scatter"]


def test_failed_or_cancelled_runs_release_the_source(scene):
    plane, rock = scene
    with pytest.raises(cs.ScatterCancelled):
        cs.scatter(plane, count=50, groups=[dict(instance=rock)], tolerance=TOL,
                   progress=lambda phase, fraction: True)
    assert cs.scatter(plane, count=50, groups=[dict(instance=rock)], tolerance=TOL)


def test_source_deleted_while_sampling(scene):
    plane, rock = scene
    job = cs.operators.job_from_settings(bpy.context, plane, warm=False)
    job.run()
    bpy.data.objects.remove(plane)
    before = snapshot()
    with pytest.raises(cs.ScatterError, match="'Ground' was deleted while it was being "
                                              "scattered; nothing was changed"):
        cs.operators.finish_job(job)
    assert snapshot() == before


def test_instance_deleted_while_sampling(scene):
    plane, rock = scene
    job = cs.operators.job_from_settings(bpy.context, plane, warm=False)
    job.run()
    bpy.data.objects.remove(rock)
    before = snapshot()
    with pytest.raises(cs.ScatterError, match="group 0 \\('rock'\\): its instance was removed"):
        cs.operators.finish_job(job)
    assert snapshot() == before


def test_result_deleted_while_resampling_is_made_again(scene):
    plane, rock = scene
    assert _op(plane) == {"FINISHED"}
    job = cs.operators.job_from_settings(bpy.context, plane, warm=True)
    job.run()
    old = plane.capacity_scatter.result
    bpy.data.objects.remove(old)
    res = cs.operators.finish_job(job)
    assert res.name == "Ground_scatter" and plane.capacity_scatter.result == res
    assert len(res.data.vertices) == 80
