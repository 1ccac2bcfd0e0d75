"""Fixtures and scene builders for the add-on tests (run inside Blender: see run.sh)."""

import glob
import os
import subprocess
import sys

import bmesh
import bpy
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
ADDON_DIR = os.path.join(ROOT, "addon")
if ADDON_DIR not in sys.path:
    sys.path.insert(0, ADDON_DIR)

import capacity_scatter  # noqa: E402

# The suite runs in Blender's own executable (Debian's blender) or in PyPI's bpy module, which has
# no executable (binary_path is empty): fresh Blender processes are started accordingly.
IS_BPY_MODULE = not bpy.app.binary_path
BPY_LAUNCH = os.path.join(HERE, "bpy_launch.py")

# Quality used by most tests: the sampler's tolerance on relative capacity error.
TOL = 1e-3


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "windowed: needs a window (Blender's executable under xvfb-run); "
                   "tests/blender/run.sh deselects these in bpy runs")


@pytest.fixture(scope="session", autouse=True)
def addon():
    capacity_scatter.register()
    yield capacity_scatter


def clear_data():
    for coll in (bpy.data.objects, bpy.data.meshes, bpy.data.node_groups, bpy.data.collections,
                 bpy.data.materials, bpy.data.cameras, bpy.data.lights, bpy.data.curves):
        for idb in list(coll):
            coll.remove(idb)


@pytest.fixture(autouse=True)
def clean_scene():
    clear_data()
    yield
    clear_data()


def link(obj):
    bpy.context.scene.collection.objects.link(obj)
    return obj


def mesh_object(name, verts, faces):
    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(v) for v in verts], [], [tuple(f) for f in faces])
    me.update()
    return link(bpy.data.objects.new(name, me))


def grid_object(name, nx, ny, x0, x1, y0, y1):
    xs = np.linspace(x0, x1, nx + 1)
    ys = np.linspace(y0, y1, ny + 1)
    verts = [(x, y, 0.0) for y in ys for x in xs]
    faces = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            faces.append((a, a + 1, a + nx + 2, a + nx + 1))
    return mesh_object(name, verts, faces)


def split_halves_object(name, n=24):
    """Unit square [-1, 1] x [-0.5, 0.5] made of two grids that touch at x = 0 but share no
    vertex, so a per-vertex density can be exactly 1 on one half and exactly c on the other."""
    xs_l = np.linspace(-1.0, 0.0, n + 1)
    xs_r = np.linspace(0.0, 1.0, n + 1)
    ys = np.linspace(-0.5, 0.5, n + 1)
    verts, faces = [], []
    for xs in (xs_l, xs_r):
        base = len(verts)
        verts += [(x, y, 0.0) for y in ys for x in xs]
        for j in range(n):
            for i in range(n):
                a = base + j * (n + 1) + i
                faces.append((a, a + 1, a + n + 2, a + n + 1))
    obj = mesh_object(name, verts, faces)
    left = np.arange(len(verts)) < (n + 1) ** 2
    return obj, left


def cube_object(name, size=0.05):
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=size)
    bm.to_mesh(me)
    bm.free()
    obj = link(bpy.data.objects.new(name, me))
    obj.location = (0.0, 0.0, -10.0)
    return obj


def scatter_scene(count):
    """The windowed sessions' scene: a 10 x 10 ground with one group instancing a small cube,
    the ground active, ``count`` samples in all. Returns (ground, rock)."""
    plane = grid_object("Ground", 30, 30, -5, 5, -5, 5)
    rock = cube_object("Rock")
    st = plane.capacity_scatter
    st.count = count
    g = st.groups.add()
    g.name = "rock"
    g.instance_object = rock
    bpy.context.view_layer.objects.active = plane
    return plane, rock

def snapshot():
    """Everything a scatter could touch, as plain Python values."""
    bpy.context.view_layer.update()
    snap = {}
    for kind in ("objects", "meshes", "node_groups", "collections", "materials"):
        snap[kind] = sorted(idb.name for idb in getattr(bpy.data, kind))
    objs = {}
    for o in bpy.data.objects:
        st = getattr(o, "capacity_scatter", None)
        objs[o.name] = dict(
            data=o.data.name if o.data else None,
            modifiers=[(m.name, m.type, getattr(m, "node_group", None) and m.node_group.name)
                       for m in o.modifiers],
            matrix=[tuple(r) for r in o.matrix_world],
            collections=sorted(c.name for c in o.users_collection),
            n_vertices=len(o.data.vertices) if o.type == "MESH" else None,
            result=st.result.name if st is not None and st.result else None,
            groups=[(g.name, g.count, g.capacity) for g in st.groups] if st is not None else None)
    snap["object_state"] = objs
    snap["scene_objects"] = sorted(o.name for o in bpy.context.scene.objects)
    return snap


def instances_by_object(point_obj):
    """{instanced object name: count} of the evaluated point object."""
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    out = {}
    for inst in dg.object_instances:
        if inst.is_instance and inst.parent is not None and inst.parent.original == point_obj:
            name = inst.object.original.name
            out[name] = out.get(name, 0) + 1
    return out


def point_data(point_obj):
    return capacity_scatter.instancing.read_points(point_obj)


def built_zip():
    """The installable zip the CMake build packs (build/dist/), or $CAPSCATTER_ZIP."""
    z = os.environ.get("CAPSCATTER_ZIP")
    if z:
        return z
    build = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
    found = sorted(glob.glob(os.path.join(build, "dist", "capacity_scatter-*.zip")))
    assert found, "no %s/dist/capacity_scatter-*.zip: build the project first" % build
    return found[-1]


def empty_user_env(tmp_path):
    """The environment of a fresh Blender whose user folders are empty directories under
    tmp_path, using the library it installs itself (no CAPSCATTER_LIBRARY)."""
    env = dict(os.environ)
    env.pop("CAPSCATTER_LIBRARY", None)
    for var in ("RESOURCES", "CONFIG", "SCRIPTS", "EXTENSIONS", "DATAFILES"):
        env["BLENDER_USER_" + var] = str(tmp_path / ("user_" + var.lower()))
    return env


def blender_command(args):
    """The command line of a fresh background Blender of the kind running the suite, for
    `blender -b [FILE.blend] -P SCRIPT [-- ARGS]` style arguments."""
    if IS_BPY_MODULE:
        return [sys.executable, BPY_LAUNCH] + list(args)
    return [os.environ.get("BLENDER", "blender"), "-b", "--factory-startup",
            "--python-exit-code", "1"] + list(args)


def run_blender(args, timeout=600, env=None):
    return subprocess.run(blender_command(args), capture_output=True, text=True,
                          timeout=timeout, env=env)
