# SPDX-License-Identifier: GPL-2.0-or-later
"""The add-on's ctypes binding (addon/capacity_scatter/native.py), loaded by its path.

``capacity_scatter/__init__.py`` imports bpy, so the binding module is loaded on its own under
a private name; it finds the library as the add-on does (its lib/ folder, or
CAPSCATTER_LIBRARY)."""

import importlib.util
import os
import sys

_NAME = "capscatter_tiles._native"
_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                     "capacity_scatter", "native.py")


def native():
    """The binding module, loaded once; raises its NativeError when the library is missing."""
    module = sys.modules.get(_NAME)
    if module is None:
        spec = importlib.util.spec_from_file_location(_NAME, _PATH)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[_NAME] = module
    if module.load() is None:
        raise module.NativeError(-1, module.load_error())
    return module
