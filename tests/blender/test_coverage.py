"""Coverage instead of count, and capacities from the instances' footprints: the counts the
panel shows before running, the counts and capacities a scatter makes, the CLI's percent."""

import json
import os

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import (ADDON_DIR, TOL, cube_object, grid_object, instances_by_object,
                      run_blender)

CLI = os.path.join(ADDON_DIR, "capacity_scatter", "cli.py")


def ground_100():
    """A 10 m x 10 m ground: 100 m^2."""
    return grid_object("Ground", 10, 10, -5, 5, -5, 5)


def test_half_coverage_with_1_square_metre_footprints_on_100_square_metres_is_50():
    ground = ground_100()
    rock = cube_object("Rock", 1.0)
    pts = cs.scatter(ground, groups=[dict(instance=rock, coverage=0.5)], tolerance=TOL)
    assert instances_by_object(pts) == {"Rock": 50}
    st = ground.capacity_scatter
    assert st.count_mode == "COVERAGE" and st.groups[0].coverage == pytest.approx(0.5)
    assert st.groups[0].capacity_from_footprint


def test_mixed_groups_get_their_coverage_and_cells_by_footprint():
    ground = ground_100()
    small = cube_object("Small", 1.0)
    big = cube_object("Big", 2.0)
    scaled = cube_object("Scaled", 1.0)
    pts = cs.scatter(ground, groups=[dict(instance=small, coverage=0.2),
                                     dict(instance=big, coverage=0.2),
                                     dict(instance=scaled, coverage=0.07, scale=(1.0, 2.0)),
                                     dict(instance=small, count=12, capacity=0.5)],
                     tolerance=TOL)
    # 0.2 x 100 / 1 = 20, 0.2 x 100 / 4 = 5, 0.07 x 100 / (7 / 3) = 3, and 12 by count.
    d = cs.instancing.read_points(pts)
    assert np.bincount(d["group"]).tolist() == [20, 5, 3, 12]
    assert instances_by_object(pts) == {"Small": 32, "Big": 5, "Scaled": 3}
    cap = d["capacity"].astype(float)
    per_group = [cap[d["group"] == k].mean() for k in range(4)]
    assert np.allclose(np.array(per_group) / per_group[0], [1.0, 4.0, 7.0 / 3.0, 0.5],
                       rtol=1e-5)
    assert cap.sum() == pytest.approx(100.0, rel=1e-5)


def test_panel_counts_before_running_are_the_scatters_counts():
    ground = grid_object("Ground", 10, 10, -5, 5, -5, 5)
    ground.scale = (2.0, 1.0, 1.0)        # 200 m^2 in the world
    small = cube_object("Small", 1.0)
    big = cube_object("Big", 2.0)
    st = ground.capacity_scatter
    st.count_mode = "COVERAGE"
    for obj, coverage in ((small, 0.1), (big, 0.3)):
        g = st.groups.add()
        g.name = obj.name
        g.instance_object = obj
        g.coverage = coverage
        g.capacity_from_footprint = True
    bpy.context.view_layer.objects.active = ground
    bpy.context.view_layer.update()
    assert cs.result_info.group_counts(st) == [20, 15]
    assert cs.result_info.capacities(st) == pytest.approx([1.0, 4.0])
    with bpy.context.temp_override(object=ground, active_object=ground):
        assert bpy.ops.capacity_scatter.scatter() == {"FINISHED"}
    pts = cs.api.current_result(ground, bpy.context.scene)
    assert instances_by_object(pts) == {"Small": 20, "Big": 15}
    assert not cs.result_info.is_out_of_date(ground)
    # A bigger instance changes the counts shown and makes the result out of date.
    big.scale = (1.0, 1.0, 1.0)
    big.data.transform(np.diag([1.5, 1.0, 1.0, 1.0]).tolist())
    big.data.update()
    bpy.context.view_layer.update()
    assert cs.result_info.group_counts(st) == [20, 10]
    assert cs.result_info.is_out_of_date(ground)


@pytest.mark.parametrize("groups, message", [
    (lambda: [dict(instance=bpy.data.objects["Rock"], coverage=0.6),
              dict(instance=bpy.data.objects["Rock"], coverage=0.5)], "add up to 1.1"),
    (lambda: [dict(instance=bpy.data.objects["Rock"], coverage=0.5, count=3)], "both a count"),
    (lambda: [dict(instance=bpy.data.objects["Flat"], coverage=0.5)], "no footprint"),
    (lambda: [dict(instance=bpy.data.objects["Rock"], coverage=1e-4)], "gives no instance"),
])
def test_bad_coverages_are_refused(groups, message):
    ground = ground_100()
    cube_object("Rock", 1.0)
    flat = grid_object("Flat", 1, 1, 0.0, 0.0, 0.0, 1.0)   # no extent in X
    flat.location = (0.0, 0.0, -10.0)
    with pytest.raises(cs.ScatterError, match=message):
        cs.scatter(ground, groups=groups(), tolerance=TOL)
    assert cs.api.current_result(ground, bpy.context.scene) is None


def test_cli_coverage_in_percent(tmp_path):
    ground_100()
    cube_object("Rock", 1.0)
    blend, out = tmp_path / "scene.blend", tmp_path / "out.blend"
    assert bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True) == {"FINISHED"}
    proc = run_blender([str(blend), "-P", CLI, "--", "--object", "Ground", "--group",
                        "Rock:30%", "--tolerance", "1e-3", "--output", str(out)])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "30 samples" in proc.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out))
    st = bpy.data.objects["Ground"].capacity_scatter
    assert json.loads(json.dumps([st.count_mode, round(st.groups[0].coverage, 6)])) == \
        ["COVERAGE", 0.3]
