# SPDX-License-Identifier: GPL-2.0-or-later
"""Capacity Scatter: capacity-constrained blue-noise scattering on mesh surfaces.

Runs on Blender 3.4 and on 4.2 or newer (versions.py; tested ones in the README), as a legacy
add-on (bl_info) or as an extension (blender_manifest.toml)."""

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
    for _m in (versions, native, parameters, features, scatter_spec, masks, density,
               surfaces, instancing, ownership, mask_properties, properties, footprint, result_info,
               mask_settings, mask_api, api, sample_files, exchange, density_preview, operators,
               live, ui_lists, panels, mask_panels, cli):
        importlib.reload(_m)
else:
    from . import (versions, native, parameters, features, scatter_spec, masks, density,
                   surfaces, instancing, ownership, mask_properties, properties, footprint,
                   result_info, mask_settings, mask_api, api, sample_files, exchange,
                   density_preview, operators, live, ui_lists, panels, mask_panels, cli)

import bpy  # noqa: E402

from .api import ScatterCancelled, ScatterError, scatter  # noqa: E402,F401
from .exchange import export_surface, import_samples  # noqa: E402,F401

_modules = (properties, footprint, operators, live, ui_lists, panels, mask_panels)
_registered = False
_cli_command = None


def register():
    global _registered, _cli_command
    if _registered:
        return
    reason = versions.unsupported_reason()
    if reason:
        raise RuntimeError(reason)
    for m in _modules:
        m.register()
    if versions.has_cli_commands():  # blender -c capacity_scatter ...
        _cli_command = bpy.utils.register_cli_command(cli.COMMAND, cli.command)
    _registered = True


def unregister():
    global _registered, _cli_command
    if not _registered:
        return
    if _cli_command is not None:
        bpy.utils.unregister_cli_command(_cli_command)
        _cli_command = None
    for m in reversed(_modules):
        m.unregister()
    _registered = False


def ensure_registered():
    """The background API stores settings on objects, which needs the property types."""
    if not _registered and not hasattr(bpy.types.Object, "capacity_scatter"):
        register()
