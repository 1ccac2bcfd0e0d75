"""make_examples.py -- builds the example scenes reproducibly, scatters, saves, renders.

    blender -b --factory-startup --python-exit-code 1 -P blend_examples/make_examples.py -- \
        [--scene terrain|sculpture|masks|all] [--out-dir blend_examples/out] \
        [--preview-dir blend_examples/previews] [--samples 16] [--size 640 360] [--no-render]

Scenes
  terrain    a rolling terrain with a vertex-painted clearing (color attribute "clearing":
             black in the clearing, white around it), three sizes of rocks as capacity groups
             (capacities 1 : 4 : 16) so big rocks own proportionally more ground.
  sculpture  a subdivided monkey head (the evaluated mesh is scattered: the Subdivision
             modifier is applied) with weight-painted density (vertex group "paint", dense on
             top, sparse below) studded with a collection of two stud shapes.
  masks      a terrain with a steep escarpment and three huts: a slope mask (0-28 degrees,
             5 degrees falloff) keeps rocks off the escarpment, an altitude mask thins them
             out towards the top, exclusion keeps every rock (and its cell) 1.5 m from each
             hut, and two sizes of rocks (capacities 1 : 9) share what is left.

Each scene is saved as <out-dir>/<scene>.blend and rendered (Cycles, CPU) to
<preview-dir>/<scene>.png. The paths are printed at the end.
"""

import argparse
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "addon"))

import bmesh  # noqa: E402
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import capacity_scatter as cs  # noqa: E402


def parse():
    p = argparse.ArgumentParser(prog="make_examples.py")
    p.add_argument("--scene", default="all", choices=["terrain", "sculpture", "masks", "all"])
    p.add_argument("--out-dir", default=os.path.join(HERE, "out"))
    p.add_argument("--preview-dir", default=os.path.join(HERE, "previews"))
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--size", type=int, nargs=2, default=[640, 360])
    p.add_argument("--no-render", action="store_true")
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    return p.parse_args(argv)


# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------

def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    cs.register()


def material(name, color, roughness=0.8):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    return m


def mesh_from_arrays(name, verts, faces):
    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(map(float, v)) for v in verts], [], [tuple(map(int, f)) for f in faces])
    me.update()
    return me


def noise2(x, y, seed):
    """Deterministic smooth pseudo-noise: a sum of a few rotated sines."""
    rng = np.random.default_rng(seed)
    h = np.zeros_like(x)
    for octave in range(5):
        ang = rng.uniform(0, math.pi)
        freq = 0.08 * 2 ** octave
        phase = rng.uniform(0, 2 * math.pi)
        u = x * math.cos(ang) + y * math.sin(ang)
        h += np.sin(u * freq + phase) / 2 ** octave
    return h


def rock_object(name, radius, seed, mat, collection):
    bm = bmesh.new()
    bmesh.ops.create_icosphere(bm, subdivisions=2, radius=radius)
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(6, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    for v in bm.verts:
        p = np.array(v.co) / radius
        bump = sum(0.18 * max(0.0, float(p @ d)) ** 3 for d in dirs)
        v.co *= (1.0 + bump - 0.1 * rng.random())
        v.co.z *= 0.6
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    for poly in me.polygons:
        poly.use_smooth = False
    me.materials.append(mat)
    obj = bpy.data.objects.new(name, me)
    collection.objects.link(obj)
    return obj


def hidden_collection(name):
    coll = bpy.data.collections.new(name)
    bpy.context.scene.collection.children.link(coll)
    coll.hide_render = True
    coll.hide_viewport = True
    return coll


def camera_and_light(location, target, sun_rotation, lens=35.0, strength=3.5):
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.data.lens = lens
    bpy.context.scene.collection.objects.link(cam)
    cam.location = location
    direction = np.array(target, float) - np.array(location, float)
    from mathutils import Vector
    cam.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    bpy.context.scene.camera = cam
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = strength
    sun.data.angle = math.radians(3)
    sun.rotation_euler = sun_rotation
    bpy.context.scene.collection.objects.link(sun)
    world = bpy.data.worlds.new("World")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.55, 0.65, 0.8, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.6
    bpy.context.scene.world = world


# ------------------------------------------------------------------------------------------
# scenes
# ------------------------------------------------------------------------------------------

def terrain_object(n, size, height):
    """A smooth-shaded grid terrain "Terrain" of n x n quads over [-size/2, size/2]^2 at
    z = height(X, Y), linked to the scene; returns it and its vertices."""
    xs = np.linspace(-size / 2, size / 2, n + 1)
    X, Y = np.meshgrid(xs, xs)
    verts = np.stack([X.ravel(), Y.ravel(), height(X, Y).ravel()], 1)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    a = (j * (n + 1) + i).ravel()
    faces = np.stack([a, a + 1, a + n + 2, a + n + 1], 1)
    me = mesh_from_arrays("Terrain", verts, faces)
    me.materials.append(material("Ground", (0.09, 0.13, 0.04), 0.95))
    terrain = bpy.data.objects.new("Terrain", me)
    bpy.context.scene.collection.objects.link(terrain)
    for p in me.polygons:
        p.use_smooth = True
    return terrain, verts


def build_terrain():
    terrain, verts = terrain_object(120, 40.0, lambda X, Y: 1.2 * noise2(X, Y, 11))
    me = terrain.data
    # The vertex-painted clearing: black (no rocks) in a soft disc, white elsewhere.
    centre = np.array([2.0, 3.0])
    r = np.hypot(verts[:, 0] - centre[0], verts[:, 1] - centre[1])
    paint = np.clip((r - 5.0) / 4.0, 0.0, 1.0)
    paint = paint * paint * (3 - 2 * paint)
    col = me.color_attributes.new("clearing", "BYTE_COLOR", "POINT")
    rgba = np.ones((len(verts), 4), np.float32)
    rgba[:, :3] = paint[:, None]
    col.data.foreach_set("color", rgba.ravel())

    rocks = hidden_collection("Rocks")
    stone = material("Stone", (0.2, 0.19, 0.17), 0.7)
    small = rock_object("RockSmall", 0.12, 1, stone, rocks)
    medium = rock_object("RockMedium", 0.3, 2, stone, rocks)
    large = rock_object("RockLarge", 0.7, 3, stone, rocks)
    pts = cs.scatter(terrain, density=("COLOR", "clearing"), seed=5, groups=[
        dict(name="small", instance=small, count=3000, capacity=1.0, scale=(0.7, 1.3)),
        dict(name="medium", instance=medium, count=500, capacity=4.0, scale=(0.8, 1.2)),
        dict(name="large", instance=large, count=60, capacity=16.0, scale=(0.8, 1.2),
             scale_to_footprint=True)])
    camera_and_light((0.0, -21.0, 13.0), (1.0, 2.0, 0.0), (math.radians(55), 0.0,
                                                          math.radians(35)), strength=2.5)
    return pts


def build_sculpture():
    bpy.ops.mesh.primitive_monkey_add(size=2.0, location=(0, 0, 0))
    head = bpy.context.object
    head.name = "Sculpture"
    head.rotation_euler = (0.0, 0.0, math.radians(-20))
    head.modifiers.new("Subdivision", "SUBSURF").levels = 2
    head.data.materials.append(material("Marble", (0.85, 0.83, 0.8), 0.35))
    for p in head.data.polygons:
        p.use_smooth = True
    co = np.empty(len(head.data.vertices) * 3, np.float32)
    head.data.vertices.foreach_get("co", co)
    z = co.reshape(-1, 3)[:, 2]
    w = np.clip((z - z.min()) / np.ptp(z), 0.0, 1.0) ** 2
    vg = head.vertex_groups.new(name="paint")
    for level in np.unique(np.round(w, 2)):
        idx = np.nonzero(np.round(w, 2) == level)[0]
        vg.add(idx.tolist(), float(level), "REPLACE")

    studs = hidden_collection("Studs")
    gold = material("Gold", (0.9, 0.6, 0.2), 0.25)
    bm = bmesh.new()
    bmesh.ops.create_cone(bm, cap_ends=True, segments=12, radius1=0.022, radius2=0.0,
                          depth=0.07)
    bmesh.ops.translate(bm, verts=bm.verts, vec=(0, 0, 0.035))
    me = bpy.data.meshes.new("Spike")
    bm.to_mesh(me)
    bm.free()
    me.materials.append(gold)
    studs.objects.link(bpy.data.objects.new("Spike", me))
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=6, radius=0.02)
    me = bpy.data.meshes.new("Bead")
    bm.to_mesh(me)
    bm.free()
    me.materials.append(gold)
    studs.objects.link(bpy.data.objects.new("Bead", me))
    pts = cs.scatter(head, count=2500, density=("VERTEX_GROUP", "paint"),
                     density_exponent=1.0, seed=2,
                     groups=[dict(name="studs", instance=studs, scale=(0.8, 1.2))])
    camera_and_light((2.0, -6.8, 1.3), (0.0, 0.0, 0.0), (math.radians(40), 0.0,
                                                         math.radians(20)), lens=50.0)
    return pts


def _escarpment_height(x, y):
    """Rolling ground with a steep escarpment rising 3 m across x = 2 .. 4."""
    t = np.clip((x - 2.0 - 0.25 * np.sin(0.3 * y)) / 2.0, 0.0, 1.0)
    return 0.6 * noise2(x, y, 7) + 3.0 * t * t * (3 - 2 * t)


def build_masks():
    terrain, _ = terrain_object(110, 30.0, _escarpment_height)
    huts = bpy.data.collections.new("Huts")
    bpy.context.scene.collection.children.link(huts)
    wood = material("Wood", (0.35, 0.2, 0.1), 0.8)
    for k, (x, y) in enumerate([(-4.0, -1.0), (-1.0, 4.0), (7.0, -3.0)]):
        bm = bmesh.new()
        bmesh.ops.create_cube(bm, size=1.0)
        hut_me = bpy.data.meshes.new("Hut%d" % k)
        bm.to_mesh(hut_me)
        bm.free()
        hut_me.materials.append(wood)
        hut = bpy.data.objects.new("Hut%d" % k, hut_me)
        hut.scale = (1.6, 1.2, 1.0)
        hut.location = (x, y, float(_escarpment_height(np.array(x), np.array(y))) + 0.4)
        hut.rotation_euler = (0.0, 0.0, 0.4 * k)
        huts.objects.link(hut)
    rocks = hidden_collection("Rocks")
    stone = material("Stone", (0.2, 0.19, 0.17), 0.7)
    small = rock_object("RockSmall", 0.14, 1, stone, rocks)
    large = rock_object("RockLarge", 0.45, 3, stone, rocks)
    pts = cs.scatter(
        terrain, seed=4,
        masks=[dict(kind="SLOPE", min=0.0, max=28.0, falloff=5.0),
               dict(kind="ALTITUDE", min=-10.0, max=1.5, falloff=2.5)],
        exclude=huts, exclude_distance=1.5,
        groups=[dict(name="small", instance=small, count=2500, capacity=1.0, scale=(0.7, 1.3)),
                dict(name="large", instance=large, count=120, capacity=9.0, scale=(0.8, 1.2))])
    camera_and_light((-2.0, -19.0, 11.0), (1.0, 1.0, 0.5), (math.radians(50), 0.0,
                                                           math.radians(-30)), strength=2.5)
    return pts


SCENES = {"terrain": build_terrain, "sculpture": build_sculpture, "masks": build_masks}


def render(path, samples, size):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 4
    scene.cycles.diffuse_bounces = 2
    scene.cycles.glossy_bounces = 2
    scene.cycles.transmission_bounces = 0
    scene.cycles.seed = 0
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 90
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


def main():
    args = parse()
    names = list(SCENES) if args.scene == "all" else [args.scene]
    os.makedirs(args.out_dir, exist_ok=True)
    os.makedirs(args.preview_dir, exist_ok=True)
    outputs = []
    for name in names:
        reset()
        t = time.perf_counter()
        pts = SCENES[name]()
        t_scatter = time.perf_counter() - t
        blend = os.path.abspath(os.path.join(args.out_dir, name + ".blend"))
        bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
        print("%s: %d samples scattered in %.1f s (object %s)"
              % (name, len(pts.data.vertices), t_scatter, pts.name))
        png = None
        if not args.no_render:
            png = os.path.abspath(os.path.join(args.preview_dir, name + ".png"))
            t = time.perf_counter()
            render(png, args.samples, args.size)
            print("%s: rendered in %.1f s" % (name, time.perf_counter() - t))
        outputs.append((name, blend, png))
    for name, blend, png in outputs:
        print("EXAMPLE %s blend=%s" % (name, blend))
        if png:
            print("EXAMPLE %s preview=%s" % (name, png))


main()
