# SPDX-License-Identifier: GPL-2.0-or-later
"""Show Density: the final density (source, masks, Adaptive, exclusion) painted on a temporary
copy of the surface, for preview.

The copy is a separate object (``.capacity_scatter_density <surface>``, parented to the
surface, not selectable, never rendered) carrying a POINT color attribute ``density`` (grey:
density / max density), and the 3D views of the screen show attribute colors in solid mode
while it exists. The user's mesh is never touched. Turning the toggle off removes the copy and
restores each view's color type; so does saving (a save_pre handler), so a saved file never
holds a preview. A bad setting removes the copy and keeps the message for the panel."""

import bpy
import numpy as np

from . import density as _density
from .parameters import ScatterError

PREFIX = ".capacity_scatter_density "
_errors = {}        # surface name -> message of the last failed preview
_shading = {}       # as_pointer() of a View3DShading -> its color_type before the preview


def preview_object(obj):
    found = bpy.data.objects.get(PREFIX + obj.name)
    return found if found is not None and found.parent == obj else None


def error(obj):
    return _errors.get(obj.name)


def _remove(obj):
    prev = preview_object(obj)
    if prev is not None:
        mesh = prev.data
        bpy.data.objects.remove(prev)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)


def _views(context):
    screen = getattr(context, "screen", None)
    if screen is None:
        return []
    return [space for area in screen.areas if area.type == "VIEW_3D"
            for space in area.spaces if space.type == "VIEW_3D"]


def _show_colors(context):
    for space in _views(context):
        key = space.shading.as_pointer()
        if key not in _shading:
            _shading[key] = space.shading.color_type
        space.shading.color_type = "VERTEX"


def _restore_colors(context):
    for space in _views(context):
        old = _shading.pop(space.shading.as_pointer(), None)
        if old is not None:
            space.shading.color_type = old


def _build(obj, context):
    from . import mask_settings, result_info
    st = obj.capacity_scatter
    spec = mask_settings.density_from_settings(st)
    counts = result_info.group_counts(st)
    count = sum(counts) if counts else st.count
    surface = _density.read_surface(
        obj, context.evaluated_depsgraph_get(), spec.source, spec.name, spec.channel,
        spec.exponent, spec.invert, spec.feature_size, uv_map=spec.uv_map,
        mask_specs=spec.masks, exclusion=spec.exclusion, count=count)
    d = surface.density if surface.density is not None else np.ones(surface.n_vertices)
    grey = (d / max(float(d.max()), 1e-300)).astype(np.float32)
    mesh = bpy.data.meshes.new(PREFIX + obj.name)
    local = surface.local_points(_lifted(surface.vertices, surface.triangles))
    mesh.vertices.add(len(local))
    mesh.vertices.foreach_set("co", local.astype(np.float32).ravel())
    t = surface.triangles
    mesh.loops.add(3 * len(t))
    mesh.loops.foreach_set("vertex_index", t.astype(np.int32).ravel())
    mesh.polygons.add(len(t))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(t), 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(t), 3, np.int32))
    mesh.update()
    attr = mesh.color_attributes.new("density", "FLOAT_COLOR", "POINT")
    rgba = np.ones((len(grey), 4), np.float32)
    rgba[:, :3] = grey[:, None]
    attr.data.foreach_set("color", rgba.ravel())
    mesh.color_attributes.active_color = attr
    prev = bpy.data.objects.new(PREFIX + obj.name, mesh)
    prev.parent = obj
    prev.hide_render = True
    prev.hide_select = True
    return prev


def _lifted(v, t):
    """Vertices moved off the surface along their normals by 1e-4 of the bounding box's
    diagonal, so the copy is drawn over the surface without z-fighting."""
    n = np.zeros_like(v)
    fn = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    for k in range(3):
        np.add.at(n, t[:, k], fn)
    length = np.linalg.norm(n, axis=1)
    n = np.divide(n, length[:, None], out=np.zeros_like(n), where=length[:, None] > 0)
    return v + 1e-4 * float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) * n


def refresh(obj, context):
    """Rebuild the preview after a setting changed (when Show Density is on)."""
    if isinstance(obj, bpy.types.Object) and obj.capacity_scatter.masks.show_density:
        _show(obj, context)


def toggle(obj, context):
    if not isinstance(obj, bpy.types.Object):
        return
    if obj.capacity_scatter.masks.show_density:
        _show(obj, context)
    else:
        _errors.pop(obj.name, None)
        _remove(obj)
        if not any(o.name.startswith(PREFIX) for o in bpy.data.objects):
            _restore_colors(context)


def _show(obj, context):
    _remove(obj)
    _errors.pop(obj.name, None)
    try:
        prev = _build(obj, context)
    except (ScatterError, _density.InputError) as ex:
        _errors[obj.name] = str(ex)
        return
    for coll in obj.users_collection:
        coll.objects.link(prev)
        break
    else:
        context.scene.collection.objects.link(prev)
    _show_colors(context)


@bpy.app.handlers.persistent
def _before_save(_dummy=None):
    """No preview is ever saved: every Show Density is turned off (which removes its copy)."""
    for obj in list(bpy.data.objects):
        st = getattr(obj, "capacity_scatter", None)
        if st is not None and st.masks.show_density:
            st.masks.show_density = False
    for prev in [o for o in bpy.data.objects if o.name.startswith(PREFIX)]:
        mesh = prev.data
        bpy.data.objects.remove(prev)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)


def register():
    if _before_save not in bpy.app.handlers.save_pre:
        bpy.app.handlers.save_pre.append(_before_save)


def unregister():
    if _before_save in bpy.app.handlers.save_pre:
        bpy.app.handlers.save_pre.remove(_before_save)
