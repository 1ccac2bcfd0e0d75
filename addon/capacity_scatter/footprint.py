# SPDX-License-Identifier: GPL-2.0-or-later
"""What coverages and footprint capacities are measured by: the footprint of a group's instance
(scatter_spec.footprint_area of its bounding box) and the world area of a scatter's surfaces.

The panel shows the counts a coverage gives before anything runs, so the area is read from the
evaluated meshes without copying them and kept until the next geometry update."""

import bpy
import numpy as np

from . import transform
from .scatter_spec import footprint_area


class FootprintError(Exception):
    """An instance whose footprint cannot be measured (turned into ScatterError by api)."""


def _box_extent(obj, depsgraph):
    """(dx, dy) of the evaluated object's bounding box in its own space: the instance is shown
    in its own space (Object Info and Collection Info without the object's transform)."""
    corners = np.array([tuple(c) for c in obj.evaluated_get(depsgraph).bound_box], np.float64)
    size = corners.max(axis=0) - corners.min(axis=0)
    return float(size[0]), float(size[1])


def instance_extents(instance, depsgraph):
    """(dx, dy) of each object a group may instance: the object, or each object of the
    collection (the instances pick one at random). Raises FootprintError for a collection
    holding collections (their instances' boxes are not those of one object)."""
    if isinstance(instance, bpy.types.Object):
        return [_box_extent(instance, depsgraph)]
    if len(instance.children) > 0:
        raise FootprintError("collection '%s' holds collections, whose footprint is not "
                             "measured: give the group a capacity and a count" % instance.name)
    return [_box_extent(o, depsgraph) for o in sorted(instance.objects, key=lambda o: o.name)]


def fill_footprints(specs, depsgraph):
    """Set each group's footprint (None without an instance, or when it cannot be measured
    and the group does not need it). Raises FootprintError for a group that needs it (a
    coverage, a capacity from the footprint)."""
    for s in specs:
        s.footprint = None
        if s.instance is None:
            continue
        try:
            s.footprint = footprint_area(instance_extents(s.instance, depsgraph), s.scale_min,
                                         s.scale_max)
        except FootprintError:
            if s.coverage is not None or s.capacity_from_footprint:
                raise


_area_cache = {}


def _object_area(obj, depsgraph):
    """World area of the evaluated mesh of ``obj`` (its triangles, transformed)."""
    mesh = obj.evaluated_get(depsgraph).data
    if mesh is None or len(mesh.polygons) == 0:
        return 0.0
    co = np.empty(3 * len(mesh.vertices), np.float32)
    mesh.vertices.foreach_get("co", co)
    if len(mesh.loop_triangles) == 0:
        mesh.calc_loop_triangles()
    tris = np.empty(3 * len(mesh.loop_triangles), np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    v = transform.frame_positions(co.reshape(-1, 3), np.array(obj.matrix_world))
    t = tris.reshape(-1, 3)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def surfaces_area(objects, depsgraph):
    """World area of the evaluated meshes of ``objects`` (the panel's estimate of what a
    scatter reads; a hidden surface counts without its modifiers)."""
    total = 0.0
    for obj in objects:
        key = (obj.as_pointer(), tuple(tuple(r) for r in obj.matrix_world))
        if key not in _area_cache:
            _area_cache[key] = _object_area(obj, depsgraph)
        total += _area_cache[key]
    return total


@bpy.app.handlers.persistent
def _forget_areas(scene, depsgraph):
    if any(u.is_updated_geometry for u in depsgraph.updates):
        _area_cache.clear()


@bpy.app.handlers.persistent
def _forget_all(*_args):
    _area_cache.clear()


def register():
    bpy.app.handlers.depsgraph_update_post.append(_forget_areas)
    bpy.app.handlers.load_post.append(_forget_all)


def unregister():
    for handlers, fn in ((bpy.app.handlers.depsgraph_update_post, _forget_areas),
                         (bpy.app.handlers.load_post, _forget_all)):
        if fn in handlers:
            handlers.remove(fn)
    _area_cache.clear()
