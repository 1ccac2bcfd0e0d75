# SPDX-License-Identifier: GPL-2.0-or-later
"""Reading the evaluated surface and its painted density into numpy arrays.

The sampler works in the object's *frame*: world axes and world scale (so areas, capacities
and spacings are true world quantities), with the origin at the object's origin (so a terrain
far from the world origin keeps full float precision). The result is stored in the object's
local space; SurfaceData converts between the three.
"""

import contextlib

import bpy
import numpy as np

from . import native, transform

CHANNELS = ("VALUE", "R", "G", "B", "A")


class InputError(Exception):
    """Bad input found while reading the surface (turned into ScatterError by the callers)."""


class SurfaceData:
    """Triangle soup of the evaluated mesh in the object's frame, plus per-vertex density (or
    None). ``matrix`` is the object's 4x4 world matrix (float64); its linear part M maps local
    to frame coordinates, its translation frame to world coordinates. Triangles are wound so
    that their normals point to the mesh's outside also under a mirroring (det M < 0) matrix."""

    __slots__ = ("vertices", "triangles", "density", "area", "n_vertices", "n_triangles",
                 "matrix")

    def frame_points(self, local):
        """Frame coordinates of local-space points (n x 3)."""
        return transform.frame_positions(local, self.matrix)

    def local_points(self, frame):
        """Local-space coordinates of frame points (n x 3)."""
        return transform.local_positions(frame, self.matrix)

    def local_normals(self, frame_normals):
        """Unit local-space normals of frame normals (n x 3)."""
        return transform.local_normals(frame_normals, self.matrix)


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


@contextlib.contextmanager
def evaluated_object(obj, depsgraph):
    """``obj`` evaluated with its modifiers, also when ``depsgraph`` skips it (hidden in the
    viewport, in an excluded or hidden collection: then its evaluated copy would be the bare
    base mesh). Such an object is pulled into the evaluation for the duration by a temporary
    object whose Geometry Nodes modifier reads it (Object Info); that helper is removed again
    on exit, so the file is left as it was."""
    obj_eval = obj.evaluated_get(depsgraph)
    if obj_eval.is_evaluated:
        yield obj_eval
        return
    ng = bpy.data.node_groups.new(".capacity_scatter_eval", "GeometryNodeTree")
    mesh = bpy.data.meshes.new(".capacity_scatter_eval")
    helper = bpy.data.objects.new(".capacity_scatter_eval", mesh)
    try:
        info = ng.nodes.new("GeometryNodeObjectInfo")
        info.inputs["Object"].default_value = obj
        helper.modifiers.new("eval", "NODES").node_group = ng
        depsgraph.scene.collection.objects.link(helper)
        depsgraph.update()
        obj_eval = obj.evaluated_get(depsgraph)
        if not obj_eval.is_evaluated:
            raise InputError("object '%s' could not be evaluated with its modifiers" % obj.name)
        yield obj_eval
    finally:
        bpy.data.objects.remove(helper)
        bpy.data.meshes.remove(mesh)
        bpy.data.node_groups.remove(ng)
        depsgraph.update()


def _check_invertible(obj, m):
    """The result lives in the object's local space: its matrix must be invertible."""
    sv = np.linalg.svd(m[:3, :3], compute_uv=False)
    if not sv[-1] > 1e-9 * sv[0]:
        raise InputError("object '%s' has a degenerate transform (a zero scale)" % obj.name)


def _read_evaluated(obj, obj_eval, source, name, channel):
    """Vertex coordinates (local, float32), loop-triangle indices, raw painted values (or
    None) and the world matrix of an evaluated object."""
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
    return co, tris, raw, obj_eval.matrix_world.copy()


def read_surface(obj, depsgraph, source="NONE", name="", channel="VALUE", exponent=1.0,
                 invert=False, feature_size=0.0):
    """Evaluated mesh of ``obj`` (modifiers applied) in the object's frame, with density.

    source: 'NONE', 'VERTEX_GROUP' or 'COLOR'; feature_size > 0 multiplies the density by the
    library's adaptive density of that strength. Raises InputError on bad input."""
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
    with evaluated_object(obj, depsgraph) as obj_eval:
        co, tris, raw, matrix = _read_evaluated(obj, obj_eval, source, name, channel)
    nv, nt = len(co) // 3, len(tris) // 3
    m = np.array(matrix, dtype=np.float64)
    v = transform.frame_positions(co.reshape(nv, 3), m)
    if not np.all(np.isfinite(v)) or not np.all(np.isfinite(m)):
        raise InputError("object '%s' has non-finite vertex coordinates" % obj.name)
    t = tris.reshape(nt, 3)
    if np.linalg.det(m[:3, :3]) < 0.0:
        t = t[:, [0, 2, 1]]   # a mirroring matrix reverses the winding, hence the normals
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    tri_area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    area = float(tri_area.sum())
    if not area > 0.0:
        raise InputError("object '%s' has zero surface area" % obj.name)
    _check_invertible(obj, m)
    density = None
    if raw is not None:
        density = shape_density(raw, exponent, invert)
        mass = float((tri_area * density[t].mean(axis=1)).sum())
        if not mass > 0.0:
            raise InputError("the density of object '%s' is zero everywhere (%s '%s')"
                             % (obj.name, "vertex group" if source == "VERTEX_GROUP"
                                else "color attribute", name))
    if feature_size > 0.0:
        density = _times_feature_size(v, t, density, feature_size)
    s = SurfaceData()
    s.vertices = v
    s.triangles = t
    s.density = density
    s.area = area
    s.n_vertices = nv
    s.n_triangles = nt
    s.matrix = m
    return s


def _times_feature_size(vertices, triangles, density, strength):
    """density (None: 1) times the adaptive density from the local feature size."""
    try:
        mesh = native.Mesh(vertices, triangles)
        try:
            rho = mesh.density_lfs(strength)
        finally:
            mesh.close()
    except native.NativeError as ex:
        raise InputError("feature size density: %s" % ex) from None
    return rho if density is None else density * rho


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
