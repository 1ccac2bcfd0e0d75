"""Runs the add-on's pytest suite in the Blender that executes this file:

    blender -b --factory-startup --python-exit-code 1 -P run_pytest.py -- [pytest args]
    build/blender-venvs/bpy-X.Y/bin/python run_pytest.py -- [pytest args]   (PyPI's bpy)

Exits with pytest's status (tests/blender/run.sh runs it in every Blender of the matrix)."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

import bpy  # noqa: E402,F401  (a bpy that fails to import fails the run here)
import pytest  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
print("[blender] running in Blender %s (%s)" % (
    bpy.app.version_string, bpy.app.binary_path or "bpy module, " + sys.executable))
code = pytest.main([HERE, "-p", "no:cacheprovider", "-ra", "--tb=short"] + args)
sys.stdout.flush()
sys.stderr.flush()
# pytest's summary line is printed above; make Blender's exit status follow pytest's (and skip
# the module's teardown at interpreter exit, which has nothing left to do).
os._exit(int(code))
