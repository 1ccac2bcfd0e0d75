"""The installable zip (built by CMake into build/dist/) installs, enables, scatters with its own
bundled library, and disables -- in a fresh Blender with an empty user configuration."""

import glob
import json
import os

import pytest

from conftest import ROOT, run_blender

SCRIPT = r'''
import json, sys
import addon_utils, bpy
assert bpy.ops.preferences.addon_install(filepath=%(zip)r, overwrite=True) == {"FINISHED"}
out = []
for _ in range(2):
    mod = addon_utils.enable("capacity_scatter", default_set=True, handle_error=None)
    import capacity_scatter as cs
    bpy.ops.mesh.primitive_plane_add(size=2)
    plane = bpy.context.object
    bpy.ops.mesh.primitive_cube_add(size=0.05, location=(0, 0, -5))
    cube = bpy.context.object
    pts = cs.scatter(plane, count=40, groups=[dict(instance=cube)])
    out.append(dict(file=mod.__file__, lib=cs.native.library_path(),
                    error=cs.native.load_error(), n=len(pts.data.vertices)))
    addon_utils.disable("capacity_scatter", default_set=True, handle_error=None)
    out[-1]["registered_after_disable"] = hasattr(bpy.types.Object, "capacity_scatter")
print("ZIP_RESULT " + json.dumps(out))
'''


def _zip():
    z = os.environ.get("CAPSCATTER_ZIP")
    if z:
        return z
    found = sorted(glob.glob(os.path.join(ROOT, "build", "dist", "capacity_scatter-*.zip")))
    return found[-1] if found else None


def test_zip_installs_and_scatters(tmp_path):
    z = _zip()
    if z is None:
        pytest.skip("no build/dist/capacity_scatter-*.zip: build the project first")
    script = tmp_path / "install.py"
    script.write_text(SCRIPT % dict(zip=z))
    env_keep = dict(os.environ)
    os.environ.pop("CAPSCATTER_LIBRARY", None)
    os.environ["BLENDER_USER_SCRIPTS"] = str(tmp_path / "scripts")
    os.environ["BLENDER_USER_CONFIG"] = str(tmp_path / "config")
    try:
        proc = run_blender(["-P", str(script)])
    finally:
        os.environ.clear()
        os.environ.update(env_keep)
    line = [l for l in proc.stdout.splitlines() if l.startswith("ZIP_RESULT ")]
    assert proc.returncode == 0 and line, (proc.stdout[-2000:], proc.stderr[-2000:])
    for run in json.loads(line[-1][len("ZIP_RESULT "):]):
        assert run["file"].startswith(str(tmp_path / "scripts"))
        assert run["lib"].startswith(str(tmp_path / "scripts"))
        assert run["error"] == ""
        assert run["n"] == 40
        assert run["registered_after_disable"] is False
