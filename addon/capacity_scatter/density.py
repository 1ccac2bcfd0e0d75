# SPDX-License-Identifier: GPL-2.0-or-later
"""Reading the evaluated surface (world space) and its painted density into numpy arrays."""

import numpy as np

from .transform import world_positions

CHANNELS = ("VALUE", "R", "G", "B", "A")


class InputError(Exception):
    """Bad input found while reading the surface (turned into ScatterError by the callers)."""


class SurfaceData:
    """World-space triangle soup of the evaluated mesh plus per-vertex density (or None)."""

    __slots__ = ("vertices", "triangles", "density", "area", "n_vertices", "n_triangles")


def _vertex_group_weights(obj, mesh, name):
    vg = obj.vertex_groups.get(name)
    if vg is None:
        raise InputError("object '%s' has no vertex group '%s'" % (obj.name, name))
    index = vg.index
    n = len(mesh.vertices)
    weights = np.zeros(n, np.float32)
    # Vertex groups have no foreach_get in the Python API; this walks only the assigned
    # (vertex, group) pairs, which is what Blender stores.
    for v in mesh.vertices:
        for g in v.groups:
            if g.group == index:
                weights[v.index] = g.weight
                break
    return weights


def _color_attribute_values(obj, mesh, name, channel):
    attrs = getattr(mesh, "color_attributes", None)
    attr = attrs.get(name) if attrs is not None else None
    if attr is None:
        # Older files: generic attributes of a color type.
        a = mesh.attributes.get(name)
        if a is not None and a.data_type in {"FLOAT_COLOR", "BYTE_COLOR"}:
            attr = a
    if attr is None:
        raise InputError("object '%s' has no color attribute '%s'" % (obj.name, name))
    if attr.domain not in {"POINT", "CORNER"}:
        raise InputError("color attribute '%s' is on the %s domain; use a vertex (POINT) or "
                         "face corner (CORNER) color attribute" % (name, attr.domain))
    n = len(attr.data)
    rgba = np.empty(n * 4, np.float32)
    attr.data.foreach_get("color", rgba)  # linear RGBA, float for both BYTE and FLOAT types
    rgba = rgba.reshape(n, 4)
    if channel == "VALUE":
        values = rgba[:, :3].max(axis=1)
    else:
        values = rgba[:, "RGBA".index(channel)].copy()
    if attr.domain == "CORNER":
        loop_vert = np.empty(len(mesh.loops), np.int32)
        mesh.loops.foreach_get("vertex_index", loop_vert)
        nv = len(mesh.vertices)
        sums = np.bincount(loop_vert, weights=values, minlength=nv)
        cnt = np.bincount(loop_vert, minlength=nv)
        values = np.where(cnt > 0, sums / np.maximum(cnt, 1), 0.0)
    return values.astype(np.float64)


def shape_density(raw, exponent=1.0, invert=False):
    """Map raw painted values to density: clamp to [0, 1], optional invert, then ** exponent."""
    d = np.clip(np.nan_to_num(raw, nan=0.0), 0.0, 1.0).astype(np.float64)
    if invert:
        d = 1.0 - d
    if exponent != 1.0:
        d = np.power(d, float(exponent))
    return d


def read_surface(obj, depsgraph, source="NONE", name="", channel="VALUE", exponent=1.0,
                 invert=False):
    """Evaluated mesh of ``obj`` (modifiers applied) in world space, with density.

    source: 'NONE', 'VERTEX_GROUP' or 'COLOR'. Raises InputError on bad input."""
    if obj is None:
        raise InputError("no object given")
    if obj.type != "MESH":
        raise InputError("object '%s' is a %s, not a mesh" % (obj.name, obj.type.lower()))
    if source not in {"NONE", "VERTEX_GROUP", "COLOR"}:
        raise InputError("unknown density source %r (use None, 'VERTEX_GROUP' or 'COLOR')"
                         % (source,))
    if channel not in CHANNELS:
        raise InputError("unknown color channel %r (use one of %s)" % (channel, ", ".join(CHANNELS)))
    if not exponent > 0.0:
        raise InputError("density exponent must be > 0 (got %r)" % (exponent,))
    obj_eval = obj.evaluated_get(depsgraph)
    mesh = obj_eval.to_mesh()
    try:
        if mesh is None or len(mesh.vertices) == 0:
            raise InputError("object '%s' has an empty mesh" % obj.name)
        nv = len(mesh.vertices)
        co = np.empty(nv * 3, np.float32)
        mesh.vertices.foreach_get("co", co)
        mesh.calc_loop_triangles()
        nt = len(mesh.loop_triangles)
        if nt == 0:
            raise InputError("object '%s' has no faces to scatter on" % obj.name)
        tris = np.empty(nt * 3, np.int32)
        mesh.loop_triangles.foreach_get("vertices", tris)
        raw = None
        if source == "VERTEX_GROUP":
            if not name:
                raise InputError("no vertex group chosen for the density")
            raw = _vertex_group_weights(obj, mesh, name)
        elif source == "COLOR":
            if not name:
                raise InputError("no color attribute chosen for the density")
            raw = _color_attribute_values(obj, mesh, name, channel)
    finally:
        obj_eval.to_mesh_clear()

    v = world_positions(co.reshape(nv, 3), obj_eval.matrix_world)
    if not np.all(np.isfinite(v)):
        raise InputError("object '%s' has non-finite vertex coordinates" % obj.name)
    t = tris.reshape(nt, 3)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    tri_area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    area = float(tri_area.sum())
    if not area > 0.0:
        raise InputError("object '%s' has zero surface area" % obj.name)
    density = None
    if raw is not None:
        density = shape_density(raw, exponent, invert)
        mass = float((tri_area * density[t].mean(axis=1)).sum())
        if not mass > 0.0:
            raise InputError("the density of object '%s' is zero everywhere (%s '%s')"
                             % (obj.name, "vertex group" if source == "VERTEX_GROUP"
                                else "color attribute", name))
    s = SurfaceData()
    s.vertices = v
    s.triangles = t
    s.density = density
    s.area = area
    s.n_vertices = nv
    s.n_triangles = nt
    return s


def triangle_masses(surface):
    v, t = surface.vertices, surface.triangles
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    if surface.density is None:
        return area
    return area * surface.density[t].mean(axis=1)


def density_at(surface, faces, barycentric):
    """Interpolated density at samples given containing triangles and (u, v)."""
    if surface.density is None:
        return np.ones(len(faces))
    d = surface.density[surface.triangles[faces]]
    u, w = barycentric[:, 0], barycentric[:, 1]
    return (1.0 - u - w) * d[:, 0] + u * d[:, 1] + w * d[:, 2]
