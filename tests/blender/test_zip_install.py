"""The installable zip (built by CMake into build/dist/) installs, enables, scatters with its own
bundled library, and disables -- in a fresh Blender with an empty user configuration."""

import json
import os

from conftest import built_zip, empty_user_env, run_blender

SCRIPT = r'''
import json, os, runpy, sys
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
    # cli.py run as a script (-P) from the installed folder uses the enabled add-on.
    cli = runpy.run_path(os.path.join(os.path.dirname(mod.__file__), "cli.py"), run_name="cli")
    out.append(dict(file=mod.__file__, lib=cs.native.library_path(),
                    error=cs.native.load_error(), n=len(pts.data.vertices),
                    cli_uses_enabled=cli["_import_addon"]() is mod))
    addon_utils.disable("capacity_scatter", default_set=True, handle_error=None)
    out[-1]["registered_after_disable"] = hasattr(bpy.types.Object, "capacity_scatter")
print("ZIP_RESULT " + json.dumps(out))
'''


def test_zip_installs_and_scatters(tmp_path):
    z = built_zip()
    script = tmp_path / "install.py"
    script.write_text(SCRIPT % dict(zip=z))
    env = empty_user_env(tmp_path)
    proc = run_blender(["-P", str(script)], env=env)
    line = [l for l in proc.stdout.splitlines() if l.startswith("ZIP_RESULT ")]
    assert proc.returncode == 0 and line, (proc.stdout[-2000:], proc.stderr[-2000:])
    for run in json.loads(line[-1][len("ZIP_RESULT "):]):
        assert run["file"].startswith(env["BLENDER_USER_SCRIPTS"])
        assert run["lib"].startswith(env["BLENDER_USER_SCRIPTS"])
        assert run["error"] == ""
        assert run["n"] == 40
        assert run["cli_uses_enabled"] is True
        assert run["registered_after_disable"] is False
