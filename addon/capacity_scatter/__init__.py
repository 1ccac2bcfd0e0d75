# SPDX-License-Identifier: GPL-2.0-or-later
"""Capacity Scatter: capacity-constrained blue-noise scattering on mesh surfaces."""

bl_info = {
    "name": "Capacity Scatter",
    "author": "Capacity Scatter contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Scatter",
    "description": "Scatter objects as capacity-constrained blue noise: every sample owns an "
                   "exact share of the (painted) surface",
    "doc_url": "",
    "category": "Object",
}

if "bpy" in locals():
    import importlib
    for _m in (native, parameters, scatter_spec, density, instancing, properties, api,
               operators, ui_lists, panels):
        importlib.reload(_m)
else:
    from . import (native, parameters, scatter_spec, density, instancing, properties, api,
                   operators, ui_lists, panels)

import bpy  # noqa: E402

from .api import ScatterCancelled, ScatterError, scatter  # noqa: E402,F401

_modules = (properties, operators, ui_lists, panels)
_registered = False


def register():
    global _registered
    if _registered:
        return
    for m in _modules:
        m.register()
    _registered = True


def unregister():
    global _registered
    if not _registered:
        return
    for m in reversed(_modules):
        m.unregister()
    _registered = False


def ensure_registered():
    """The background API stores settings on objects, which needs the property types."""
    if not _registered and not hasattr(bpy.types.Object, "capacity_scatter"):
        register()
