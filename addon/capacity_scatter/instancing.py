# SPDX-License-Identifier: GPL-2.0-or-later
"""The result: a point-cloud mesh object (one vertex per sample, with attributes) and the
Geometry Nodes modifier that instances each capacity group's object or collection on it.

The point object is a child of the surface object (identity parent inverse): its vertices are
in the surface's local space, so the result follows the surface when it moves and keeps full
float precision far from the world origin. The node tree undoes the parent's scale, shear and
mirroring on the instances (see frame_compensation), so instances keep their own shape.

Point attributes (POINT domain):
  sample_normal FLOAT_VECTOR  unit outward surface normal, local space (a local normal n is
                              the world normal M^-T n; 3.4 reserves the name "normal")
  group         INT           capacity group index
  capacity      FLOAT         target capacity t_i (density-weighted world area, "mass")
  mass          FLOAT         achieved cell mass m_i
  weight        FLOAT         power weight w_i (used by Re-scatter as the warm start)
  id            INT           stable id (kept by Re-scatter; drives the random spin/scale)
  footprint     FLOAT         sqrt(cell area / mean cell area of the group), cell area =
                              capacity / density at the sample (1 when density is uniform)
  display_rank  FLOAT         the sample's rank for the display percentage (viewport.py)
"""

import math

import bpy
import numpy as np
from mathutils import Matrix

from . import versions, viewport
from .transform import world_positions

MODIFIER_NAME = "Capacity Scatter"
ATTRIBUTES = ("sample_normal", "group", "capacity", "mass", "weight", "id", "footprint",
              "display_rank")
DISPLAY_MODES = ("FULL", "BOUNDS", "POINTS")


# ------------------------------------------------------------------------------------------
# Point cloud mesh
# ------------------------------------------------------------------------------------------

def _set_attr(mesh, name, data_type, values, prop):
    attr = mesh.attributes.get(name)
    if attr is not None:
        mesh.attributes.remove(attr)
    attr = mesh.attributes.new(name, data_type, "POINT")
    if attr is None:
        raise RuntimeError("cannot create the point attribute '%s'" % name)
    attr.data.foreach_set(prop, values)


def new_point_mesh(name, positions, normals, groups, capacities, masses, weights, ids,
                   footprint, display_rank):
    """A vertex-only mesh holding the samples (positions and normals in local space)."""
    n = len(positions)
    mesh = bpy.data.meshes.new(name)
    try:
        mesh.vertices.add(n)
        mesh.vertices.foreach_set("co", np.ascontiguousarray(positions, np.float32).ravel())
        _set_attr(mesh, "sample_normal", "FLOAT_VECTOR",
                  np.ascontiguousarray(normals, np.float32).ravel(), "vector")
        _set_attr(mesh, "group", "INT", np.ascontiguousarray(groups, np.int32), "value")
        _set_attr(mesh, "capacity", "FLOAT", np.ascontiguousarray(capacities, np.float32),
                  "value")
        _set_attr(mesh, "mass", "FLOAT", np.ascontiguousarray(masses, np.float32), "value")
        _set_attr(mesh, "weight", "FLOAT", np.ascontiguousarray(weights, np.float32), "value")
        _set_attr(mesh, "id", "INT", np.ascontiguousarray(ids, np.int32), "value")
        _set_attr(mesh, "footprint", "FLOAT", np.ascontiguousarray(footprint, np.float32),
                  "value")
        _set_attr(mesh, "display_rank", "FLOAT",
                  np.ascontiguousarray(display_rank, np.float32), "value")
        mesh.update()
    except Exception:
        bpy.data.meshes.remove(mesh)
        raise
    return mesh


def world_matrix(obj):
    """obj's world matrix from its parent's, current also before the next depsgraph update."""
    if obj.parent is None:
        return obj.matrix_world.copy()
    return world_matrix(obj.parent) @ obj.matrix_parent_inverse @ obj.matrix_basis


def read_points(obj):
    """Positions ("local": the stored local-space coordinates; "positions": world space, in
    float64) and attributes of a result object (for warm starts and tests)."""
    mesh = obj.data
    n = len(mesh.vertices)
    co = np.empty(n * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    local = co.reshape(n, 3).astype(np.float64)
    out = {"local": local, "positions": world_positions(local, world_matrix(obj))}
    for name in ATTRIBUTES:
        attr = mesh.attributes.get(name)
        if attr is None or attr.domain != "POINT":
            continue
        if attr.data_type == "FLOAT_VECTOR":
            buf = np.empty(n * 3, np.float32)
            attr.data.foreach_get("vector", buf)
            buf = buf.reshape(n, 3)
        elif attr.data_type == "INT":
            buf = np.empty(n, np.int32)
            attr.data.foreach_get("value", buf)
        else:
            buf = np.empty(n, np.float32)
            attr.data.foreach_get("value", buf)
        out[name] = buf
    return out


# ------------------------------------------------------------------------------------------
# What can be instanced
# ------------------------------------------------------------------------------------------

# Object types whose geometry Object Info / Collection Info pass on as an instance.
_GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "META", "FONT", "CURVES", "POINTCLOUD", "VOLUME"}


def _has_geometry(obj):
    return obj.type in _GEOMETRY_TYPES or (
        obj.type == "EMPTY" and obj.instance_type == "COLLECTION"
        and obj.instance_collection is not None)


def _kind(obj):
    return obj.type.lower().replace("_", " ").replace("gpencil", "grease pencil")


def instance_problem(instance, surface, destination, result=None):
    """Why instancing ``instance`` (an object or a collection) on the result of ``surface``
    would give a wrong result, or None. ``result`` is the result object being replaced, or
    None when a new one goes to the collection ``destination``. An instance that holds the
    surface or the result makes a dependency cycle (Blender then shows no instances); one
    without geometry shows nothing."""
    if isinstance(instance, bpy.types.Object):
        if instance == surface:
            return "'%s' is the surface itself" % instance.name
        if result is not None and instance == result:
            return "'%s' is the scatter result itself" % instance.name
        if not _has_geometry(instance):
            return "'%s' is a %s, which has no geometry to instance" % (instance.name,
                                                                       _kind(instance))
        return None
    objects = set(instance.all_objects)
    if surface in objects:
        return ("collection '%s' holds the surface '%s' (a dependency cycle: instance a "
                "collection without it)" % (instance.name, surface.name))
    if result is not None and result in objects or result is None and (
            destination == instance or destination in instance.children_recursive):
        return ("collection '%s' would hold the result (a dependency cycle: put the instances "
                "in a collection of their own)" % instance.name)
    for obj in sorted(objects, key=lambda o: o.name):
        if not _has_geometry(obj):
            return ("collection '%s' holds '%s', a %s, which has no geometry to instance"
                    % (instance.name, obj.name, _kind(obj)))
    return None


def in_scene(collection, scene):
    """True when ``collection`` is the scene's collection or one of its descendants."""
    return collection == scene.collection or collection in scene.collection.children_recursive


# ------------------------------------------------------------------------------------------
# Geometry Nodes tree
# ------------------------------------------------------------------------------------------

def _sock(sockets, name, index=0):
    """The index-th *enabled* socket called ``name`` (several hidden sockets share names)."""
    found = [s for s in sockets if s.name == name and getattr(s, "enabled", True)]
    if len(found) <= index:
        raise KeyError("node socket '%s' not found" % name)
    return found[index]


def _new_interface(ng):
    if versions.has_node_interface():
        ng.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        ng.interface.new_socket(name="Geometry", in_out="OUTPUT",
                                socket_type="NodeSocketGeometry")
        ng.is_modifier = True
    else:
        ng.inputs.new("NodeSocketGeometry", "Geometry")
        ng.outputs.new("NodeSocketGeometry", "Geometry")


class _Builder:
    def __init__(self, ng):
        self.ng = ng
        self.nodes = ng.nodes
        self.links = ng.links
        self.x = 0

    def node(self, idname, x, y, **props):
        n = self.nodes.new(idname)
        n.location = (x, y)
        for k, v in props.items():
            setattr(n, k, v)
        return n

    def link(self, out_socket, in_socket):
        self.links.new(out_socket, in_socket)

    def named(self, name, data_type, x, y):
        n = self.node("GeometryNodeInputNamedAttribute", x, y, data_type=data_type)
        _sock(n.inputs, "Name").default_value = name
        return _sock(n.outputs, "Attribute")

    def random(self, data_type, lo, hi, seed, x, y):
        n = self.node("FunctionNodeRandomValue", x, y, data_type=data_type)
        _sock(n.inputs, "Min").default_value = lo
        _sock(n.inputs, "Max").default_value = hi
        # The socket holds a 32-bit int: fold the derived seed (>= 0) into it.
        _sock(n.inputs, "Seed").default_value = seed % 2 ** 31
        return _sock(n.outputs, "Value")


def frame_compensation(matrix):
    """How the node tree undoes the point object's own linear transform M (3x3) on instances.

    With M = U diag(sigma) V^T (U, V rotations; sigma carries the sign of det M), an instance
    whose local transform is V diag(1/sigma) Q s ends up in the world as U Q s: a rotation and
    the instance's own scale, not stretched, sheared or mirrored by M. Q aligns Z to the
    direction diag(1/sigma) V^T n of a local normal n, which U maps to the world normal M^-T n.
    Returns None when M is (close to) the identity, else (V as an XYZ Euler, sigma); a rotation
    times a uniform scale gives V = I."""
    m = np.asarray(matrix, np.float64)[:3, :3]
    scale = abs(np.linalg.det(m)) ** (1.0 / 3.0)
    if np.allclose(m.T @ m, scale * scale * np.eye(3), rtol=0.0, atol=1e-6 * scale * scale) \
            and np.linalg.det(m) > 0.0:
        if abs(scale - 1.0) < 1e-6:
            return None
        return (0.0, 0.0, 0.0), np.full(3, scale)
    u, sigma, vt = np.linalg.svd(m)
    v = vt.T
    if np.linalg.det(u) < 0.0:
        u[:, 2] *= -1.0
        sigma[2] *= -1.0
    if np.linalg.det(v) < 0.0:
        v[:, 2] *= -1.0
        sigma[2] *= -1.0
    euler = Matrix([tuple(r) for r in v]).to_euler("XYZ")
    return tuple(euler), sigma


def _up_vector(b, frame, y):
    """Output socket of the direction the instances' Z axis is aligned to (see
    frame_compensation): the stored normal, or diag(1/sigma) V^T times it."""
    up = b.named("sample_normal", "FLOAT_VECTOR", -1150, y + 120)
    if frame is None:
        return up
    euler, sigma = frame
    if any(euler):
        rot = b.node("ShaderNodeVectorRotate", -1000, y + 120, rotation_type="EULER_XYZ",
                     invert=True)
        b.link(up, _sock(rot.inputs, "Vector"))
        _sock(rot.inputs, "Rotation").default_value = euler
        up = _sock(rot.outputs, "Vector")
    mul = b.node("ShaderNodeVectorMath", -850, y + 120, operation="MULTIPLY")
    b.link(up, mul.inputs[0])
    mul.inputs[1].default_value = tuple(1.0 / sigma)
    return mul.outputs[0]


def _compensate(b, frame, instances, y):
    """Apply V diag(1/sigma) to each instance about its own position (object space)."""
    if frame is None:
        return instances
    euler, sigma = frame
    pos = _sock(b.node("GeometryNodeInputPosition", 150, y - 250).outputs, "Position")
    sc = b.node("GeometryNodeScaleInstances", 250, y)
    b.link(instances, _sock(sc.inputs, "Instances"))
    _sock(sc.inputs, "Scale").default_value = tuple(1.0 / sigma)
    b.link(pos, _sock(sc.inputs, "Center"))
    _sock(sc.inputs, "Local Space").default_value = False
    out = _sock(sc.outputs, "Instances")
    if any(euler):
        rot = b.node("GeometryNodeRotateInstances", 350, y)
        b.link(out, _sock(rot.inputs, "Instances"))
        _sock(rot.inputs, "Rotation").default_value = euler
        b.link(pos, _sock(rot.inputs, "Pivot Point"))
        _sock(rot.inputs, "Local Space").default_value = False
        out = _sock(rot.outputs, "Instances")
    return out


def _rotation(b, g, k, seed, y, up):
    """Output socket of the rotation for group k (aligned to ``up``, spun about it)."""
    spin = max(0.0, min(1.0, g.random_spin)) * 2.0 * math.pi
    use_rotation_type = versions.has_rotation_sockets()
    rot = None
    if g.align_to_normal:
        idname = ("FunctionNodeAlignRotationToVector" if use_rotation_type
                  else "FunctionNodeAlignEulerToVector")
        n = b.node(idname, -600, y + 120, axis="Z")
        b.link(up, _sock(n.inputs, "Vector"))
        rot = _sock(n.outputs, "Rotation")
    if spin > 0.0:
        angle = b.random("FLOAT", 0.0, spin, seed + 7919 * k + 1, -600, y - 60)
        if use_rotation_type:
            aa = b.node("FunctionNodeAxisAngleToRotation", -400, y - 60)
            _sock(aa.inputs, "Axis").default_value = (0.0, 0.0, 1.0)
            b.link(angle, _sock(aa.inputs, "Angle"))
            n = b.node("FunctionNodeRotateRotation", -250, y + 40, rotation_space="LOCAL")
            if rot is not None:
                b.link(rot, _sock(n.inputs, "Rotation"))
            b.link(_sock(aa.outputs, "Rotation"), _sock(n.inputs, "Rotate By"))
        else:
            n = b.node("FunctionNodeRotateEuler", -250, y + 40, type="AXIS_ANGLE", space="LOCAL")
            _sock(n.inputs, "Axis").default_value = (0.0, 0.0, 1.0)
            if rot is not None:
                b.link(rot, _sock(n.inputs, "Rotation"))
            b.link(angle, _sock(n.inputs, "Angle"))
        rot = _sock(n.outputs, "Rotation")
    return rot


def build_node_tree(ng, groups, display="FULL", seed=0, matrix=None, view=None, scene=None):
    """(Re)build the instancing node tree for a list of scatter_spec.GroupSpec, for a point
    object whose world matrix is ``matrix`` (None: the identity). ``view``: the
    parameters.ViewportSettings (None: show everything), culling by the camera of ``scene``
    (its lens, sensor and resolution are read now; the camera's moves are followed live)."""
    if display not in DISPLAY_MODES:
        raise ValueError("display must be one of %s" % (DISPLAY_MODES,))
    ng.nodes.clear()
    b = _Builder(ng)
    gin = b.node("NodeGroupInput", -1200, 0)
    gout = b.node("NodeGroupOutput", 900, 0)
    points = gin.outputs[0]
    if view is not None and view.filters:
        camera = scene.camera if scene is not None else None
        points = _viewport_filter(b, points, view, camera, scene, -2400, 600)
    viewport_bounds = display == "BOUNDS"
    join = b.node("GeometryNodeJoinGeometry", 450, 0)
    frame = frame_compensation(matrix) if matrix is not None else None
    n_inst = 0
    for k, g in enumerate(groups):
        if g.instance is None:
            continue
        y = -450 * k
        n_inst += 1
        is_collection = isinstance(g.instance, bpy.types.Collection)
        if is_collection:
            src = b.node("GeometryNodeCollectionInfo", -850, y + 300, transform_space="ORIGINAL")
            src.inputs["Collection"].default_value = g.instance
            _sock(src.inputs, "Separate Children").default_value = True
            _sock(src.inputs, "Reset Children").default_value = True
            # The output is "Geometry" in 3.4 and "Instances" in 4.2+ (both tested).
            geo = _sock(src.outputs, "Instances" if "Instances" in src.outputs else "Geometry")
        else:
            src = b.node("GeometryNodeObjectInfo", -850, y + 300, transform_space="ORIGINAL")
            src.inputs["Object"].default_value = g.instance
            _sock(src.inputs, "As Instance").default_value = True
            geo = _sock(src.outputs, "Geometry")
        if viewport_bounds:
            if is_collection:
                bsrc = src
            else:
                bsrc = b.node("GeometryNodeObjectInfo", -850, y + 200, transform_space="ORIGINAL")
                bsrc.inputs["Object"].default_value = g.instance
                _sock(bsrc.inputs, "As Instance").default_value = False
            bb = b.node("GeometryNodeBoundBox", -650, y + 250)
            b.link(_sock(bsrc.outputs, "Geometry" if not is_collection else geo.name),
                   _sock(bb.inputs, "Geometry"))
            isv = b.node("GeometryNodeIsViewport", -650, y + 350)
            sw = b.node("GeometryNodeSwitch", -450, y + 300, input_type="GEOMETRY")
            b.link(_sock(isv.outputs, "Is Viewport"), _sock(sw.inputs, "Switch"))
            b.link(geo, _sock(sw.inputs, "False"))
            b.link(_sock(bb.outputs, "Bounding Box"), _sock(sw.inputs, "True"))
            geo = _sock(sw.outputs, "Output")
        sel = b.node("FunctionNodeCompare", -600, y + 200, data_type="INT", operation="EQUAL")
        b.link(b.named("group", "INT", -850, y + 50), _sock(sel.inputs, "A"))
        _sock(sel.inputs, "B").default_value = k
        iop = b.node("GeometryNodeInstanceOnPoints", 100, y)
        b.link(points, _sock(iop.inputs, "Points"))
        b.link(_sock(sel.outputs, "Result"), _sock(iop.inputs, "Selection"))
        b.link(geo, _sock(iop.inputs, "Instance"))
        if is_collection and not viewport_bounds:
            _sock(iop.inputs, "Pick Instance").default_value = True
            b.link(b.random("INT", 0, 1 << 30, seed + 7919 * k + 2, -250, y - 200),
                   _sock(iop.inputs, "Instance Index"))
        rot = _rotation(b, g, k, seed, y, _up_vector(b, frame, y) if g.align_to_normal else None)
        if rot is not None:
            b.link(rot, _sock(iop.inputs, "Rotation"))
        lo, hi = min(g.scale_min, g.scale_max), max(g.scale_min, g.scale_max)
        scale = None
        if lo != hi:
            scale = b.random("FLOAT", lo, hi, seed + 7919 * k + 3, -400, y - 300)
        if g.scale_to_footprint:
            mul = b.node("ShaderNodeMath", -150, y - 300, operation="MULTIPLY")
            b.link(b.named("footprint", "FLOAT", -400, y - 420), mul.inputs[0])
            if scale is not None:
                b.link(scale, mul.inputs[1])
            else:
                mul.inputs[1].default_value = lo
            scale = mul.outputs[0]
        if scale is not None:
            b.link(scale, _sock(iop.inputs, "Scale"))
        else:
            _sock(iop.inputs, "Scale").default_value = (lo, lo, lo)
        b.link(_compensate(b, frame, _sock(iop.outputs, "Instances"), y), join.inputs[0])
    result = join.outputs[0] if n_inst else points
    if display == "POINTS" and n_inst:
        isv = b.node("GeometryNodeIsViewport", 450, 200)
        sw = b.node("GeometryNodeSwitch", 650, 0, input_type="GEOMETRY")
        b.link(_sock(isv.outputs, "Is Viewport"), _sock(sw.inputs, "Switch"))
        b.link(result, _sock(sw.inputs, "False"))
        b.link(points, _sock(sw.inputs, "True"))
        result = _sock(sw.outputs, "Output")
    b.link(result, gout.inputs[0])
    return ng


# ------------------------------------------------------------------------------------------
# Viewport filter: display percentage and camera culling (viewport.py has the rules)
# ------------------------------------------------------------------------------------------

def _rotate(b, vector, rotation, invert, x, y):
    """Output socket of ``vector`` rotated by (the inverse of) an Object Info rotation: an
    Euler vector before 4.2, a rotation socket from 4.2."""
    if versions.has_rotation_sockets():
        if invert:
            inv = b.node("FunctionNodeInvertRotation", x - 150, y)
            b.link(rotation, _sock(inv.inputs, "Rotation"))
            rotation = _sock(inv.outputs, "Rotation")
        n = b.node("FunctionNodeRotateVector", x, y)
        b.link(vector, _sock(n.inputs, "Vector"))
        b.link(rotation, _sock(n.inputs, "Rotation"))
    else:
        n = b.node("ShaderNodeVectorRotate", x, y, rotation_type="EULER_XYZ", invert=invert)
        b.link(vector, _sock(n.inputs, "Vector"))
        b.link(rotation, _sock(n.inputs, "Rotation"))
    return _sock(n.outputs, "Vector")


def _vector_math(b, operation, a, c, x, y):
    n = b.node("ShaderNodeVectorMath", x, y, operation=operation)
    b.link(a, n.inputs[0])
    b.link(c, n.inputs[1])
    return n.outputs[0]


def _math(b, operation, x, y, *inputs):
    """A Math node; each input is a socket or a number."""
    n = b.node("ShaderNodeMath", x, y, operation=operation)
    for k, v in enumerate(inputs):
        if isinstance(v, (int, float)):
            n.inputs[k].default_value = v
        else:
            b.link(v, n.inputs[k])
    return n.outputs[0]


def _boolean(b, operation, x, y, *inputs):
    n = b.node("FunctionNodeBooleanMath", x, y, operation=operation)
    for k, v in enumerate(inputs):
        b.link(v, n.inputs[k])
    return n.outputs[0]


def _compare(b, operation, a, c, x, y):
    n = b.node("FunctionNodeCompare", x, y, data_type="FLOAT", operation=operation)
    for sock, v in ((_sock(n.inputs, "A"), a), (_sock(n.inputs, "B"), c)):
        if isinstance(v, (int, float)):
            sock.default_value = v
        else:
            b.link(v, sock)
    return _sock(n.outputs, "Result")


def _camera_space(b, camera, x, y):
    """Output socket of each point's position in ``camera``'s space: the point object's and
    the camera's world transforms are read live (Object Info), so moving either is followed."""
    me = b.node("GeometryNodeObjectInfo", x, y + 150, transform_space="ORIGINAL")
    b.link(_sock(b.node("GeometryNodeSelfObject", x - 200, y + 150).outputs, "Self Object"),
           _sock(me.inputs, "Object"))
    cam = b.node("GeometryNodeObjectInfo", x, y - 150, transform_space="ORIGINAL")
    cam.inputs["Object"].default_value = camera
    v = _vector_math(b, "MULTIPLY", _sock(b.node("GeometryNodeInputPosition", x, y).outputs,
                                          "Position"), _sock(me.outputs, "Scale"), x + 200, y)
    v = _rotate(b, v, _sock(me.outputs, "Rotation"), False, x + 400, y)
    v = _vector_math(b, "ADD", v, _sock(me.outputs, "Location"), x + 600, y)
    v = _vector_math(b, "SUBTRACT", v, _sock(cam.outputs, "Location"), x + 800, y)
    v = _rotate(b, v, _sock(cam.outputs, "Rotation"), True, x + 1100, y)
    return _vector_math(b, "DIVIDE", v, _sock(cam.outputs, "Scale"), x + 1300, y)


def _outside_view(b, camera, scene, margin, x, y):
    """Output socket: True for the points outside the camera's view widened by ``margin``."""
    perspective = camera.data.type == "PERSP"
    u0, v0, uh, vh = viewport.view_bounds(
        [tuple(c) for c in camera.data.view_frame(scene=scene)], perspective, margin)
    xyz = b.node("ShaderNodeSeparateXYZ", x + 1500, y)
    b.link(_camera_space(b, camera, x, y), xyz.inputs[0])
    px, py, pz = (_sock(xyz.outputs, a) for a in "XYZ")
    s = _math(b, "MULTIPLY", x + 1700, y - 200, pz, -1.0) if perspective else 1.0
    inside = []
    for k, (p, c, h) in enumerate(((px, u0, uh), (py, v0, vh))):
        yk = y + 200 - 200 * k
        off = _math(b, "ABSOLUTE", x + 2000, yk, _math(b, "MULTIPLY_ADD", x + 1850, yk, s, -c, p)
                    if perspective else _math(b, "SUBTRACT", x + 1850, yk, p, c))
        inside.append(_compare(b, "LESS_EQUAL", off,
                               _math(b, "MULTIPLY", x + 2000, yk - 100, s, h) if perspective
                               else h, x + 2150, yk))
    if not perspective:
        inside.append(_compare(b, "LESS_THAN", pz, 0.0, x + 2150, y - 200))
    both = inside[0]
    for more in inside[1:]:
        both = _boolean(b, "AND", x + 2300, y, both, more)
    return _boolean(b, "NOT", x + 2450, y, both)


def _viewport_filter(b, points, view, camera, scene, x, y):
    """``points`` without those the viewport settings ``view`` (parameters.ViewportSettings)
    hide: beyond the display percentage (viewport only; by the stored display_rank) and, when
    culling and ``camera`` is given, outside its view (viewport, or everywhere)."""
    is_viewport = _sock(b.node("GeometryNodeIsViewport", x, y + 300).outputs, "Is Viewport")
    hide = None
    if view.percentage < 100.0:
        beyond = _compare(b, "GREATER_EQUAL", b.named("display_rank", "FLOAT", x, y + 150),
                          float(viewport.threshold(view.percentage)), x + 200, y + 150)
        hide = _boolean(b, "AND", x + 400, y + 150, is_viewport, beyond)
    if view.culling != "NONE" and camera is not None:
        out = _outside_view(b, camera, scene, view.margin, x - 2600, y - 300)
        if view.culling == "VIEWPORT":
            out = _boolean(b, "AND", x + 400, y - 150, is_viewport, out)
        hide = out if hide is None else _boolean(b, "OR", x + 600, y, hide, out)
    if hide is None:
        return points
    delete = b.node("GeometryNodeDeleteGeometry", x + 800, y, domain="POINT", mode="ALL")
    b.link(points, _sock(delete.inputs, "Geometry"))
    b.link(hide, _sock(delete.inputs, "Selection"))
    return _sock(delete.outputs, "Geometry")


def new_node_tree(name, groups, display="FULL", seed=0, matrix=None, view=None, scene=None):
    ng = bpy.data.node_groups.new(name, "GeometryNodeTree")
    try:
        _new_interface(ng)
        build_node_tree(ng, groups, display, seed, matrix, view, scene)
    except Exception:
        bpy.data.node_groups.remove(ng)
        raise
    return ng


def attach_modifier(obj, ng):
    mod = obj.modifiers.get(MODIFIER_NAME)
    if mod is None or mod.type != "NODES":
        mod = obj.modifiers.new(MODIFIER_NAME, "NODES")
    mod.node_group = ng
    return mod


def attach_to_source(obj, source):
    """Make the point object a child of its surface object with no offset, so its local space
    is the surface's local space."""
    obj.parent = source
    obj.matrix_parent_inverse.identity()
    obj.matrix_basis.identity()


def visible_collection(obj, view_layer):
    """Where a new result of ``obj`` goes: the first of obj's collections that the view layer
    shows (not excluded, not hidden, nor any parent of it), else the scene's own collection."""
    for coll in obj.users_collection:
        if _visible_path(view_layer.layer_collection, coll):
            return coll
    return view_layer.layer_collection.collection


def _visible_path(layer, collection):
    """True when ``collection`` is reached from ``layer`` through shown layer collections."""
    if layer.exclude or layer.hide_viewport or layer.collection.hide_viewport:
        return False
    if layer.collection == collection:
        return True
    return any(_visible_path(child, collection) for child in layer.children)


def modifier_tree(obj):
    mod = obj.modifiers.get(MODIFIER_NAME) if obj is not None else None
    if mod is None or mod.type != "NODES":
        return None
    return mod.node_group


def count_instances(obj, depsgraph):
    """Number of object instances the evaluated point object generates (an instanced
    collection that itself instances a collection adds each of its objects)."""
    # Compared with the evaluated object itself: going through each instance's ``.original``
    # costs more than the iteration does (bench/addon_overhead.py).
    evaluated = obj.evaluated_get(depsgraph)
    return sum(1 for inst in depsgraph.object_instances
               if inst.is_instance and inst.parent == evaluated)


class ResultState:
    """What replacing a result object's data changes (mesh, node tree, parenting), kept so a
    failed replacement can be undone; free() drops the old data once the new one stands."""

    def __init__(self, obj):
        self.obj = obj
        self.mesh = obj.data
        self.tree = modifier_tree(obj)
        self.parent = obj.parent
        self.parent_inverse = obj.matrix_parent_inverse.copy()
        self.basis = obj.matrix_basis.copy()

    def restore(self):
        obj = self.obj
        obj.data = self.mesh
        obj.parent = self.parent
        obj.matrix_parent_inverse = self.parent_inverse
        obj.matrix_basis = self.basis
        if self.tree is not None:
            attach_modifier(obj, self.tree)

    def free(self):
        if self.mesh is not None and self.mesh.users == 0:
            bpy.data.meshes.remove(self.mesh)
        if self.tree is not None and self.tree.users == 0:
            bpy.data.node_groups.remove(self.tree)


def make_real(obj, depsgraph, collection):
    """Turn the instances of a result object into real objects (linked duplicates) in
    ``collection``. Returns the new objects."""
    todo = []
    for inst in depsgraph.object_instances:
        if inst.is_instance and inst.parent is not None and inst.parent.original == obj:
            todo.append((inst.object.original, inst.matrix_world.copy()))
    made = []
    for src, matrix in todo:
        new = bpy.data.objects.new(src.name, src.data)
        new.matrix_world = matrix
        collection.objects.link(new)
        made.append(new)
    return made
