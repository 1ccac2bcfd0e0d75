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

from . import features as _features
from . import masks, native, transform

CHANNELS = ("VALUE", "R", "G", "B", "A")


class InputError(Exception):
    """Bad input found while reading the surface (turned into ScatterError by the callers)."""


class SurfaceData:
    """Triangle soup of the evaluated mesh in the object's frame, plus per-vertex density (or
    None). ``matrix`` is the object's 4x4 world matrix (float64); its linear part M maps local
    to frame coordinates, its translation frame to world coordinates. Triangles are wound so
    that their normals point to the mesh's outside also under a mirroring (det M < 0) matrix.
    ``feature_edges``: the feature curves as (a, b) pairs of these vertices (k x 2), or None
    when the scatter keeps no samples on features."""

    __slots__ = ("vertices", "triangles", "density", "area", "n_vertices", "n_triangles",
                 "matrix", "feature_edges")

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


def _lookup_attribute(obj, mesh, name, colour_only):
    attr = None
    if colour_only:
        attrs = getattr(mesh, "color_attributes", None)
        attr = attrs.get(name) if attrs is not None else None
    if attr is None:
        # Older files keep colors as generic attributes of a color type.
        attr = mesh.attributes.get(name)
    kinds = {"FLOAT_COLOR", "BYTE_COLOR"} | (set() if colour_only else {"FLOAT"})
    if attr is None or (colour_only and attr.data_type not in kinds):
        raise InputError("object '%s' has no %s '%s'" % (
            obj.name, "color attribute" if colour_only else "attribute", name))
    if attr.data_type not in kinds:
        raise InputError("attribute '%s' holds %s values; use a float or color attribute"
                         % (name, attr.data_type.lower().replace("_", " ")))
    domains = {"POINT", "CORNER"} if colour_only else {"POINT", "CORNER", "FACE"}
    if attr.domain not in domains:
        raise InputError("attribute '%s' is on the %s domain; use the %s domain" % (
            name, attr.domain, " or ".join(sorted(domains))))
    return attr


def _attribute_values(obj, mesh, name, channel, colour_only, tri_loops, tri_faces):
    """A float or color attribute's values: per vertex (nv,) on the POINT domain, else per
    triangle corner (nt, 3) (CORNER: the loop's value, FACE: the polygon's)."""
    attr = _lookup_attribute(obj, mesh, name, colour_only)
    n = len(attr.data)
    if attr.data_type == "FLOAT":
        values = np.empty(n, np.float32)
        attr.data.foreach_get("value", values)
    else:
        rgba = np.empty(n * 4, np.float32)
        attr.data.foreach_get("color", rgba)  # linear RGBA, float for both BYTE and FLOAT
        rgba = rgba.reshape(n, 4)
        values = (rgba[:, :3].max(axis=1) if channel == "VALUE"
                  else rgba[:, "RGBA".index(channel)].copy())
    values = values.astype(np.float64)
    if attr.domain == "CORNER":
        return values[tri_loops]
    if attr.domain == "FACE":
        return np.repeat(values[tri_faces][:, None], 3, axis=1)
    return values


def _image_values(obj, mesh, image, uv_map, channel, tri_loops):
    """An image's values at the triangles' corners through a UV map (nt, 3)."""
    img = bpy.data.images.get(image) if isinstance(image, str) else image
    if img is None:
        raise InputError("there is no image '%s' in this file" % image)
    uv_layers = mesh.uv_layers
    layer = uv_layers.get(uv_map) if uv_map else uv_layers.active
    if layer is None:
        raise InputError("object '%s' has no UV map%s for the image density" % (
            obj.name, " '%s'" % uv_map if uv_map else ""))
    w, h = img.size
    channels = img.channels
    if w == 0 or h == 0 or channels == 0 or len(img.pixels) != w * h * channels:
        raise InputError("image '%s' has no pixels (is its file missing?)" % img.name)
    px = np.empty(w * h * channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, channels)
    if channels < 4:
        px = np.concatenate([px] + [px[:, :, -1:]] * (4 - channels), axis=2)
    uv = np.empty(len(layer.data) * 2, np.float32)
    layer.data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2)[tri_loops.ravel()]
    return masks.sample_image(px, uv, channel).reshape(-1, 3)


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


SOURCES = ("NONE", "VERTEX_GROUP", "COLOR", "ATTRIBUTE", "IMAGE")


def sharp_edges(mesh):
    """The (a, b) vertex pairs of the edges marked Sharp: Blender 4.1 and newer store the mark
    as the boolean EDGE attribute ``sharp_edge`` (absent when no edge is sharp), older ones as
    ``MeshEdge.use_edge_sharp``."""
    ne = len(mesh.edges)
    flags = np.zeros(ne, bool)
    attr = mesh.attributes.get("sharp_edge")
    if attr is not None and attr.domain == "EDGE" and attr.data_type == "BOOLEAN":
        attr.data.foreach_get("value", flags)
    elif ne and hasattr(mesh.edges[0], "use_edge_sharp"):
        mesh.edges.foreach_get("use_edge_sharp", flags)
    pairs = np.empty(ne * 2, np.int32)
    mesh.edges.foreach_get("vertices", pairs)
    return pairs.reshape(ne, 2)[flags]


def _read_evaluated(obj, obj_eval, source, name, channel, uv_map, sharp=False):
    """Vertex coordinates (local, float32), loop-triangle indices (they index the mesh's
    vertices, as its edges do), raw density values (None, per vertex (nv,) or per triangle
    corner (nt, 3)), the world matrix of an evaluated object, and with ``sharp`` its edges
    marked Sharp (sharp_edges; else None)."""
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
        loops = np.empty(nt * 3, np.int32)
        mesh.loop_triangles.foreach_get("loops", loops)
        loops = loops.reshape(nt, 3)
        faces = np.empty(nt, np.int32)
        mesh.loop_triangles.foreach_get("polygon_index", faces)
        raw = None
        if source != "NONE" and not name:
            raise InputError("no %s chosen for the density" % _SOURCE_WORDS[source])
        if source == "VERTEX_GROUP":
            raw = _vertex_group_weights(obj, mesh, name)
        elif source in {"COLOR", "ATTRIBUTE"}:
            raw = _attribute_values(obj, mesh, name, channel, source == "COLOR", loops, faces)
        elif source == "IMAGE":
            raw = _image_values(obj, mesh, name, uv_map, channel, loops)
        marked = sharp_edges(mesh) if sharp else None
    finally:
        obj_eval.to_mesh_clear()
    return co, tris, raw, obj_eval.matrix_world.copy(), marked


_SOURCE_WORDS = {"VERTEX_GROUP": "vertex group", "COLOR": "color attribute",
                 "ATTRIBUTE": "attribute", "IMAGE": "image"}


def read_zone(objects, depsgraph, label, curves=False):
    """World-space geometry of the evaluated ``objects`` for a zone: (vertices, triangles,
    edges) arrays. Meshes give their triangles and edges, curves (when ``curves``) their
    evaluated edges. Raises InputError for another kind of object or one without geometry."""
    kinds = {"MESH", "CURVE"} if curves else {"MESH"}
    verts, tris, edges, base = [], [], [], 0
    for o in objects:
        if not hasattr(o, "type") or o.type not in kinds:
            what = getattr(o, "type", type(o).__name__).lower()
            raise InputError("%s: object '%s' (%s) is not a %s" % (
                label, getattr(o, "name", o), what, " or ".join(sorted(k.lower() for k in kinds))))
        with evaluated_object(o, depsgraph) as o_eval:
            mesh = o_eval.to_mesh()
            try:
                nv = len(mesh.vertices) if mesh is not None else 0
                if nv == 0:
                    raise InputError("%s: object '%s' has no geometry" % (label, o.name))
                co = np.empty(nv * 3, np.float32)
                mesh.vertices.foreach_get("co", co)
                mesh.calc_loop_triangles()
                t = np.empty(len(mesh.loop_triangles) * 3, np.int32)
                mesh.loop_triangles.foreach_get("vertices", t)
                e = np.empty(len(mesh.edges) * 2, np.int32)
                mesh.edges.foreach_get("vertices", e)
                m = np.array(o_eval.matrix_world, dtype=np.float64)
            finally:
                o_eval.to_mesh_clear()
        verts.append(transform.frame_positions(co.reshape(nv, 3), m) + m[:3, 3])
        tris.append(t.reshape(-1, 3) + base)
        edges.append(e.reshape(-1, 2) + base)
        base += nv
    return np.concatenate(verts), np.concatenate(tris), np.concatenate(edges)


def _zone(objects, depsgraph, label, origin, curves):
    """A native.Zone of the objects' geometry in the surface's frame (origin subtracted)."""
    v, t, e = read_zone(objects, depsgraph, label, curves)
    try:
        return native.Zone(v - origin, t, e)
    except native.NativeError as ex:
        raise InputError("%s: %s" % (label, ex)) from None


def _check_zone_objects(obj, objects, label):
    for o in objects:
        if o == obj:
            raise InputError("%s: the surface '%s' cannot be one of its own objects"
                             % (label, obj.name))


def _mask_factor(mask, mesh, origin, depsgraph):
    """One mask's factor per triangle corner (nt, 3), by the library (capscatter_mask_evaluate
    on ``mesh``, the surface in its frame)."""
    try:
        if mask.kind == "SLOPE":
            return mesh.mask(native.MASK_SLOPE, mask.lo, mask.hi, mask.falloff)
        if mask.kind == "ALTITUDE":
            return mesh.mask(native.MASK_ALTITUDE, mask.lo, mask.hi, mask.falloff,
                             z_offset=origin[2])
        zone = _zone(mask.objects, depsgraph, "proximity mask", origin, curves=True)
        try:
            kind = native.MASK_AVOID if mask.mode == "AVOID" else native.MASK_ATTRACT
            return mesh.mask(kind, mask.distance, 0.0, mask.falloff, zone=zone)
        finally:
            zone.close()
    except native.NativeError as ex:
        raise InputError("%s mask: %s" % (mask.kind.lower(), ex)) from None


def _with_geometry(v, t, body):
    """body(native.Mesh of the surface's geometry, uniform density)."""
    try:
        mesh = native.Mesh(v, t)
    except native.NativeError as ex:
        raise InputError(str(ex)) from None
    try:
        return body(mesh)
    finally:
        mesh.close()


def _as_corners(values, t):
    return values if values.ndim == 2 else values[t]


def read_surface(obj, depsgraph, source="NONE", name="", channel="VALUE", exponent=1.0,
                 invert=False, feature_size=0.0, *, uv_map="", mask_specs=(), exclusion=None,
                 count=1, features=None):
    """Evaluated mesh of ``obj`` (modifiers applied) in the object's frame, with density.

    source: 'NONE', 'VERTEX_GROUP', 'COLOR' (name: a color attribute), 'ATTRIBUTE' (any float
    or color attribute on points, corners or faces) or 'IMAGE' (name: an image, sampled at
    the corners through ``uv_map``, '' = the active UV map); feature_size > 0 multiplies the
    density by the library's adaptive density of that strength; mask_specs (masks.MaskSpec)
    multiply it too; exclusion (masks.ExclusionSpec or None) zeroes it near objects (its
    automatic tolerance from ``count``); features (features.FeatureSpec or None) gives its
    feature curves (feature_edges). The returned mesh is the one to sample: vertices split
    where corner values differ and triangles refined near an exclusion zone, the feature
    curves carried over to it. Raises InputError on bad input."""
    if obj is None:
        raise InputError("no object given")
    if obj.type != "MESH":
        raise InputError("object '%s' is a %s, not a mesh" % (obj.name, obj.type.lower()))
    if source not in SOURCES:
        raise InputError("unknown density source %r (use None, %s)"
                         % (source, ", ".join("'%s'" % k for k in SOURCES[1:])))
    if channel not in CHANNELS:
        raise InputError("unknown color channel %r (use one of %s)" % (channel, ", ".join(CHANNELS)))
    if not exponent > 0.0:
        raise InputError("density exponent must be > 0 (got %r)" % (exponent,))
    for m in mask_specs:
        if m.kind == "PROXIMITY":
            _check_zone_objects(obj, m.objects, "proximity mask")
    if exclusion is not None:
        _check_zone_objects(obj, exclusion.objects, "exclusion")
    with evaluated_object(obj, depsgraph) as obj_eval:
        co, tris, raw, matrix, marked = _read_evaluated(obj, obj_eval, source, name, channel,
                                                        uv_map, features is not None
                                                        and features.sharp)
    nv, nt = len(co) // 3, len(tris) // 3
    m = np.array(matrix, dtype=np.float64)
    v = transform.frame_positions(co.reshape(nv, 3), m)
    if not np.all(np.isfinite(v)) or not np.all(np.isfinite(m)):
        raise InputError("object '%s' has non-finite vertex coordinates" % obj.name)
    t = tris.reshape(nt, 3)
    if np.linalg.det(m[:3, :3]) < 0.0:
        t = t[:, [0, 2, 1]]   # a mirroring matrix reverses the winding, hence the normals
        if raw is not None and raw.ndim == 2:
            raw = raw[:, [0, 2, 1]]
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    tri_area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    area = float(tri_area.sum())
    if not area > 0.0:
        raise InputError("object '%s' has zero surface area" % obj.name)
    _check_invertible(obj, m)
    origin = m[:3, 3]
    edges = None if features is None else _feature_edges(obj, v, t, marked, features)
    factors = []
    if raw is not None:
        factors.append(shape_density(raw, exponent, invert))
        _check_mass(obj, tri_area, t, factors[0], "%s '%s'" % (_SOURCE_WORDS[source], name))
    if feature_size > 0.0:
        factors.append(_feature_size(v, t, feature_size))
    if mask_specs:
        factors += _with_geometry(v, t, lambda mesh: [
            _mask_factor(mask, mesh, origin, depsgraph) for mask in mask_specs])
    density = None
    if factors:
        corner = np.ones((nt, 3))
        for f in factors:
            corner = corner * _as_corners(f, t)
        _check_mass(obj, tri_area, t, corner, "with its masks" if mask_specs else "")
        parent_t = t
        v, t, density = _with_geometry(v, t, lambda mesh: mesh.split_corners(corner))
        if edges is not None:
            edges = _features.derived_edges(edges, parent_t, t,
                                            *_features.identity_parents(len(t)))
            _check_unsplit(obj, v, edges, "the density differs between the faces there (a "
                           "face or corner attribute, an image or the slope mask)")
    if exclusion is not None:
        v, t, density, edges = _exclude(obj, v, t, density, exclusion, origin, depsgraph,
                                        area, count, edges)
    s = SurfaceData()
    s.vertices = v
    s.triangles = t
    s.density = density
    s.area = area
    s.n_vertices = len(v)
    s.n_triangles = len(t)
    s.matrix = m
    s.feature_edges = edges
    return s


def _check_unsplit(obj, v, edges, why):
    """features.check_unsplit, as an InputError."""
    try:
        _features.check_unsplit(v, edges, obj.name, why)
    except _features.ScatterError as ex:
        raise InputError(str(ex)) from None


def _feature_edges(obj, v, t, marked, spec):
    """The feature curves of the surface (v, t) for ``spec`` (features.FeatureSpec): the edges
    ``marked`` Sharp that are sides of its triangles, with those the library finds by angle and
    on the boundary (capscatter_feature_edges), as unique (a, b) pairs."""
    found = [np.zeros((0, 2), np.int32)]
    if marked is not None:
        found.append(_features.face_edges(marked, t, len(v)))
    if spec.angle is not None or spec.boundary:
        try:
            found.append(_with_geometry(v, t, lambda mesh: mesh.feature_edges(spec.angle,
                                                                              spec.boundary)))
        except native.NativeError as ex:
            raise InputError("feature edges: %s" % ex) from None
    edges = _features.unique_edges(np.concatenate(found), len(v))
    _check_unsplit(obj, v, edges, "the mesh has duplicate vertices there (merge them by "
                   "distance)")
    return edges


def _check_mass(obj, tri_area, t, values, what):
    """InputError when ``values`` (per vertex or per corner) give the surface no mass."""
    mass = float((tri_area * _as_corners(values, t).mean(axis=1)).sum())
    if not mass > 0.0:
        raise InputError("the density of object '%s' is zero everywhere%s"
                         % (obj.name, " (%s)" % what if what else ""))


def _exclude(obj, v, t, density, exclusion, origin, depsgraph, area, count, edges=None):
    """The surface refined near the exclusion zone with zero density within its distance:
    (vertices, triangles, density, the feature ``edges`` carried over or None)."""
    tolerance = exclusion.tolerance
    if tolerance is None:
        tolerance = masks.automatic_tolerance(area, count)
    zone = _zone(exclusion.objects, depsgraph, "exclusion", origin, curves=False)
    parent_t = t
    try:
        mesh = native.Mesh(v, t, density)
        try:
            v, t, d, face, uv = mesh.exclude(zone, exclusion.distance, tolerance, parents=True)
        finally:
            mesh.close()
    except native.NativeError as ex:
        raise InputError("exclusion: %s" % ex) from None
    finally:
        zone.close()
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    _check_mass(obj, 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1), t, d,
                "within the exclusion distance")
    if edges is not None:
        edges = _features.derived_edges(edges, parent_t, t, face, uv)
    return v, t, d, edges


def _feature_size(vertices, triangles, strength):
    """The adaptive density from the local feature size, per vertex."""
    try:
        mesh = native.Mesh(vertices, triangles)
        try:
            return mesh.density_lfs(strength)
        finally:
            mesh.close()
    except native.NativeError as ex:
        raise InputError("feature size density: %s" % ex) from None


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
