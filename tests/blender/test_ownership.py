"""A result belongs to exactly one source (issue: duplicated sources and results, deleted
sources), and a points-only API run leaves settings the panel repeats."""

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object, point_data, snapshot


def _duplicate(obj):
    """Shift+D: a full copy of the object with its custom properties (and so its settings)."""
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    with bpy.context.temp_override(active_object=obj, object=obj, selected_objects=[obj],
                                   selected_editable_objects=[obj]):
        assert bpy.ops.object.duplicate() == {"FINISHED"}
    copy = bpy.context.view_layer.objects.active
    assert copy is not None and copy != obj
    return copy


def _op(name, obj, **kw):
    with bpy.context.temp_override(object=obj, active_object=obj):
        return getattr(bpy.ops.capacity_scatter, name)(**kw)


def _poll(name, obj):
    with bpy.context.temp_override(object=obj, active_object=obj):
        return getattr(bpy.ops.capacity_scatter, name).poll()


@pytest.fixture
def scattered():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)
    rock = cube_object("Rock")
    pts = cs.scatter(plane, count=60, groups=[dict(instance=rock)], tolerance=TOL, seed=1)
    return plane, rock, pts


def test_duplicated_source_does_not_own_the_result(scattered):
    plane, rock, pts = scattered
    before = point_data(pts)["positions"].copy()
    copy = _duplicate(plane)
    assert copy.capacity_scatter.result == pts       # what Shift+D copies
    assert not _poll("clear", copy) and not _poll("make_real", copy)
    # Scatter on the copy makes its own result and leaves the original's alone.
    copy.capacity_scatter.groups[0].count = 30
    assert _op("scatter", copy) == {"FINISHED"}
    mine = copy.capacity_scatter.result
    assert mine is not None and mine != pts and len(mine.data.vertices) == 30
    assert mine.capacity_scatter.source == copy
    assert plane.capacity_scatter.result == pts and pts.capacity_scatter.source == plane
    assert np.array_equal(point_data(pts)["positions"], before)
    # Clear on the copy deletes only the copy's result.
    mine_name = mine.name
    assert _op("clear", copy) == {"FINISHED"}
    assert pts.name in bpy.data.objects and mine_name not in bpy.data.objects
    assert plane.capacity_scatter.result == pts


def test_duplicated_source_rescatter_is_refused(scattered):
    plane, rock, pts = scattered
    copy = _duplicate(plane)
    before = snapshot()
    with pytest.raises(RuntimeError, match="no scatter result"):
        _op("scatter", copy, warm=True)
    assert snapshot() == before


def test_duplicated_result_is_nobodys(scattered):
    plane, rock, pts = scattered
    copy = _duplicate(pts)
    assert copy.capacity_scatter.source == plane      # what Shift+D copies
    assert not _poll("clear", copy) and not _poll("scatter", copy)
    with bpy.context.temp_override(object=copy, active_object=copy):
        assert not cs.panels.CAPSCATTER_PT_scatter.poll(bpy.context)
    assert pts.name in bpy.data.objects and plane.capacity_scatter.result == pts
    # The real result still leads to its source.
    assert _poll("clear", pts)
    assert _op("clear", pts) == {"FINISHED"}
    assert plane.capacity_scatter.result is None and copy.name in bpy.data.objects


def test_result_of_a_deleted_source_is_not_a_surface(scattered):
    plane, rock, pts = scattered
    bpy.data.objects.remove(plane)
    assert pts.capacity_scatter.source is None
    assert not _poll("scatter", pts)
    # The panels hide for it too.
    with bpy.context.temp_override(object=pts, active_object=pts):
        assert not cs.panels.CAPSCATTER_PT_scatter.poll(bpy.context)


def test_points_only_api_run_repeats_from_the_panel():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)
    pts = cs.scatter(plane, count=40, tolerance=TOL)
    st = plane.capacity_scatter
    assert st.result == pts and len(st.groups) == 0
    assert _op("scatter", plane, warm=True) == {"FINISHED"}
    assert st.result == pts and len(pts.data.vertices) == 40
    assert _op("scatter", plane) == {"FINISHED"}
    assert len(st.result.data.vertices) == 40
    st.count = 50
    assert _op("scatter", plane, warm=True) == {"FINISHED"}
    assert len(st.result.data.vertices) == 50
