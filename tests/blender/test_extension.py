"""The built zip as a Blender extension (4.2+): Blender's own validator accepts it, and in a fresh
Blender with an empty user folder it installs, enables, scatters with its bundled library, runs
its command-line entry, disables and uninstalls. Blender 3.4 has no extensions (its install is
test_zip_install.py)."""

import json
import os
import subprocess
import sys

import bpy
import pytest

from conftest import IS_BPY_MODULE, ROOT, built_zip, empty_user_env, run_blender

HAS_EXTENSIONS = bpy.app.version >= (4, 2, 0)
needs_extensions = pytest.mark.skipif(
    not HAS_EXTENSIONS, reason="Blender %s has no extensions" % bpy.app.version_string)
REPO = "user_default"
MODULE = "bl_ext.%s.capacity_scatter" % REPO

SCRIPT = r'''
import json, os, sys
import addon_utils, bpy
zip_path, scene, output = %(zip)r, %(scene)r, %(output)r
out = {}
out["install"] = sorted(bpy.ops.extensions.package_install_files(
    filepath=zip_path, repo=%(repo)r, enable_on_install=True))
cs = sys.modules[%(module)r]
out["file"] = cs.__file__
out["lib"] = cs.native.library_path()
out["load_error"] = cs.native.load_error()
out["registered"] = hasattr(bpy.types.Object, "capacity_scatter")
out["cli_command"] = cs._cli_command is not None
out["top_level"] = "capacity_scatter" in sys.modules
bpy.ops.mesh.primitive_plane_add(size=2)
plane = bpy.context.object
bpy.ops.mesh.primitive_cube_add(size=0.05, location=(0, 0, -5))
pts = cs.scatter(plane, count=40, groups=[dict(instance=bpy.context.object)], seed=1)
out["n"] = len(pts.data.vertices)
# The command `blender -c capacity_scatter ...` runs cs.cli.command with the arguments after it.
out["cli_status"] = cs.cli.command(["--blend", scene, "--object", "Ground", "--count", "30",
                                    "--group", "Rock", "--seed", "2", "--output", output])
# cli.py run as a script (-P) from the extension's folder uses the enabled extension.
import runpy
cli = runpy.run_path(os.path.join(os.path.dirname(cs.__file__), "cli.py"), run_name="cli")
out["cli_script_uses_extension"] = cli["_import_addon"]() is cs
out["top_level_after_cli"] = "capacity_scatter" in sys.modules
addon_utils.disable(%(module)r, default_set=True, handle_error=None)
out["registered_after_disable"] = hasattr(bpy.types.Object, "capacity_scatter")
repo = [r for r in bpy.context.preferences.extensions.repos if r.module == %(repo)r][0]
out["installed_dir"] = os.path.isdir(os.path.join(repo.directory, "capacity_scatter"))
out["uninstall"] = sorted(bpy.ops.extensions.package_uninstall(
    repo_directory=repo.directory, pkg_id="capacity_scatter"))
out["installed_dir_after_uninstall"] = os.path.isdir(os.path.join(repo.directory,
                                                                  "capacity_scatter"))
print("EXT_RESULT " + json.dumps(out))
'''

SCENE_SCRIPT = r'''
import bpy
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8, size=2)
bpy.context.object.name = "Ground"
bpy.ops.mesh.primitive_cube_add(size=0.05, location=(0, 0, -5))
bpy.context.object.name = "Rock"
bpy.ops.wm.save_as_mainfile(filepath=%(scene)r)
'''


def validator():
    """blender_ext.py, the extension validator shipped with the Blender under test."""
    path = os.path.join(bpy.utils.system_resource("SCRIPTS"), "addons_core", "bl_pkg", "cli",
                        "blender_ext.py")
    assert os.path.isfile(path), path
    return path


def python_for_tools():
    """A Python to run Blender's tool scripts with: the bpy run's own interpreter, or the one
    Debian's blender is built against (sys.executable there is Blender itself)."""
    if IS_BPY_MODULE:
        return sys.executable
    return "/usr/bin/python%d.%d" % sys.version_info[:2]


@needs_extensions
def test_validator_accepts_the_zip():
    proc = subprocess.run([python_for_tools(), validator(), "validate", built_zip()],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, (proc.stdout, proc.stderr)
    assert "Success" in proc.stdout, proc.stdout


@needs_extensions
def test_validator_refuses_a_long_tagline(tmp_path):
    """The check above can fail: the validator rejects the old 70-character tagline."""
    src = os.path.join(ROOT, "addon", "capacity_scatter", "blender_manifest.toml")
    pkg = tmp_path / "capacity_scatter"
    pkg.mkdir()
    with open(src) as f:
        text = f.read()
    (pkg / "blender_manifest.toml").write_text(text.replace(
        'tagline = "', 'tagline = "Scatter objects as capacity-constrained blue noise on ', 1))
    proc = subprocess.run([python_for_tools(), validator(), "validate", str(pkg)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "tagline" in proc.stdout + proc.stderr


@needs_extensions
def test_extension_installs_scatters_and_uninstalls(tmp_path):
    env = empty_user_env(tmp_path)
    scene, output = tmp_path / "scene.blend", tmp_path / "out.blend"
    (tmp_path / "scene.py").write_text(SCENE_SCRIPT % dict(scene=str(scene)))
    proc = run_blender(["-P", str(tmp_path / "scene.py")], env=env)
    assert proc.returncode == 0 and scene.is_file(), proc.stderr[-2000:]
    (tmp_path / "ext.py").write_text(SCRIPT % dict(zip=built_zip(), scene=str(scene),
                                                   output=str(output), repo=REPO,
                                                   module=MODULE))
    proc = run_blender(["-P", str(tmp_path / "ext.py")], env=env)
    line = [l for l in proc.stdout.splitlines() if l.startswith("EXT_RESULT ")]
    assert proc.returncode == 0 and line, (proc.stdout[-3000:], proc.stderr[-3000:])
    r = json.loads(line[-1][len("EXT_RESULT "):])
    ext_dir = env["BLENDER_USER_EXTENSIONS"]
    assert r["install"] == ["FINISHED"]
    assert r["file"].startswith(ext_dir), r
    assert r["lib"].startswith(ext_dir), r
    assert r["load_error"] == ""
    assert r["registered"] and r["cli_command"]
    assert r["n"] == 40
    assert r["cli_status"] == 0 and r["cli_script_uses_extension"] is True
    assert output.is_file()
    # The extension never imports a second, top-level copy of itself.
    assert not r["top_level"] and not r["top_level_after_cli"]
    assert r["registered_after_disable"] is False
    assert r["installed_dir"] and r["uninstall"] == ["FINISHED"]
    assert r["installed_dir_after_uninstall"] is False


INSTALL_SCRIPT = r'''
import bpy
assert bpy.ops.extensions.package_install_files(
    filepath=%(zip)r, repo=%(repo)r, enable_on_install=True) == {"FINISHED"}
assert bpy.ops.wm.save_userpref() == {"FINISHED"}
'''


@pytest.mark.skipif(IS_BPY_MODULE or not HAS_EXTENSIONS,
                    reason="`blender -c` needs Blender's executable, 4.2 or newer (bpy runs call "
                           "the command's function in the test above)")
def test_blender_c_command_of_the_installed_extension(tmp_path):
    env = empty_user_env(tmp_path)
    scene, output = tmp_path / "scene.blend", tmp_path / "out.blend"
    (tmp_path / "scene.py").write_text(SCENE_SCRIPT % dict(scene=str(scene)))
    (tmp_path / "install.py").write_text(INSTALL_SCRIPT % dict(zip=built_zip(), repo=REPO))
    for script in ("scene.py", "install.py"):
        proc = run_blender(["-P", str(tmp_path / script)], env=env)
        assert proc.returncode == 0, proc.stderr[-2000:]
    # No --factory-startup: the saved preferences enable the extension, which registers -c.
    proc = subprocess.run([os.environ.get("BLENDER", "blender"), "-c", "capacity_scatter",
                           "--blend", str(scene), "--object", "Ground", "--count", "30",
                           "--group", "Rock", "--output", str(output)],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, (proc.stdout[-2000:], proc.stderr[-2000:])
    assert output.is_file() and str(output) in proc.stdout
