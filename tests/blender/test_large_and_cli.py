"""100K instances through a saved .blend, and the command-line entry point."""

import json
import os

import bpy
import pytest

import capacity_scatter as cs
from conftest import ADDON_DIR, ROOT, cube_object, grid_object, instances_by_object, run_blender

CLI = os.path.join(ADDON_DIR, "capacity_scatter", "cli.py")

COUNT_SCRIPT = r'''
import json, sys
sys.path.insert(0, %(addon)r)
import bpy
import capacity_scatter
capacity_scatter.register()
pts = bpy.data.objects[%(points)r]
dg = bpy.context.evaluated_depsgraph_get()
n = sum(1 for i in dg.object_instances
        if i.is_instance and i.parent is not None and i.parent.original == pts)
src = bpy.data.objects[%(source)r]
st = src.capacity_scatter
print("RESULT " + json.dumps(dict(
    instances=n, vertices=len(pts.data.vertices),
    result=st.result.name if st.result else None,
    groups=[(g.name, g.count, g.capacity, g.instance_object.name if g.instance_object else None)
            for g in st.groups],
    attributes=sorted(a.name for a in pts.data.attributes if not a.name.startswith(".")))))
'''


def _reopen(blend, points, source, tmp_path):
    script = tmp_path / "count.py"
    script.write_text(COUNT_SCRIPT % dict(addon=ADDON_DIR, points=points, source=source))
    proc = run_blender([str(blend), "-P", str(script)])
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = [l for l in proc.stdout.splitlines() if l.startswith("RESULT ")]
    assert line, proc.stdout[-2000:]
    return json.loads(line[-1][len("RESULT "):])


def test_100k_instances_saved_and_reopened(tmp_path):
    plane = grid_object("Terrain", 60, 60, -50, 50, -50, 50)
    small, big = cube_object("Small", 0.2), cube_object("Big", 0.4)
    pts = cs.scatter(plane, groups=[dict(instance=small, count=80000, capacity=1.0),
                                    dict(instance=big, count=20000, capacity=4.0)],
                     seed=7, tolerance=1e-2, max_rounds=4, randomness=False)
    assert len(pts.data.vertices) == 100000
    assert instances_by_object(pts) == {"Small": 80000, "Big": 20000}
    blend = tmp_path / "big.blend"
    assert bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True) == {"FINISHED"}
    info = _reopen(blend, pts.name, plane.name, tmp_path)
    assert info["instances"] == 100000
    assert info["vertices"] == 100000
    assert info["result"] == pts.name
    assert info["groups"] == [["group 0", 80000, 1.0, "Small"], ["group 1", 20000, 4.0, "Big"]]
    for name in cs.instancing.ATTRIBUTES:
        assert name in info["attributes"]


def _scene_file(tmp_path):
    plane = grid_object("Ground", 10, 10, -2, 2, -2, 2)
    plane.vertex_groups.new(name="dens").add(list(range(len(plane.data.vertices))), 1.0,
                                             "REPLACE")
    cube_object("RockA", 0.05)
    cube_object("RockB", 0.1)
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    return blend


def test_cli_scatter_and_save(tmp_path):
    blend = _scene_file(tmp_path)
    out = tmp_path / "out.blend"
    proc = run_blender([str(blend), "-P", CLI, "--", "--object", "Ground", "--count", "300",
                        "--density", "vgroup:dens", "--group", "RockA::1",
                        "--group", "RockB:100:4", "--seed", "2", "--tolerance", "1e-3",
                        "--output", str(out)])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert str(out) in proc.stdout
    assert out.is_file()
    assert not [p for p in os.listdir(tmp_path) if ".tmp" in p]
    info = _reopen(out, "Ground_scatter", "Ground", tmp_path)
    assert info["instances"] == 300
    assert [g[1] for g in info["groups"]] == [200, 100]


def test_cli_help_and_errors(tmp_path):
    proc = run_blender(["-P", CLI, "--", "--help"])
    assert proc.returncode == 0
    assert "--object" in proc.stdout and "--output" in proc.stdout
    blend = _scene_file(tmp_path)
    out = tmp_path / "never.blend"
    cases = [
        (["--object", "Nope", "--count", "10", "--output", str(out)], "no object named 'Nope'"),
        (["--object", "Ground", "--count", "10", "--group", "Ghost", "--output", str(out)],
         "'Ghost' is neither"),
        (["--object", "Ground", "--count", "10", "--group", "RockA:3", "--output", str(out)],
         "do not add up"),
        (["--object", "Ground", "--count", "10", "--density", "paint", "--output", str(out)],
         "bad --density"),
        (["--object", "Ground", "--count", "10"], "--output"),
    ]
    for args, message in cases:
        proc = run_blender([str(blend), "-P", CLI, "--"] + args)
        assert proc.returncode != 0, args
        assert message in proc.stderr, (args, proc.stderr[-1000:])
        assert not out.exists()
