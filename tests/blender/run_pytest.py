"""Entry point inside Blender: `blender -b --factory-startup -P run_pytest.py -- [pytest args]`."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "addon"))

import pytest  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main([HERE, "-p", "no:cacheprovider", "-ra", "--tb=short"] + args)
sys.stdout.flush()
sys.stderr.flush()
# pytest's summary line is printed above; make Blender's exit status follow pytest's.
os._exit(int(code))
