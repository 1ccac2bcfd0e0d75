"""The add-on's bpy-free modules, imported without Blender.

``capacity_scatter/__init__.py`` imports bpy, so the package is stood in for by an empty module
whose ``__path__`` is the add-on folder: ``import capacity_scatter.scatter_spec`` then loads only
that module and what it imports itself (a bpy import would fail here, which is the point)."""

import os
import sys
import types

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PACKAGE_DIR = os.path.join(ROOT, "addon", "capacity_scatter")

if "capacity_scatter" not in sys.modules:
    package = types.ModuleType("capacity_scatter")
    package.__path__ = [PACKAGE_DIR]
    sys.modules["capacity_scatter"] = package
