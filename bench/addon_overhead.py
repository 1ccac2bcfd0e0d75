"""addon_overhead.py -- the Blender add-on's own Python overhead for a large scatter.

    blender -b --factory-startup --python-exit-code 1 -P bench/addon_overhead.py -- \
        [--count 100000] [--grid 256] [--output bench/results/addon.json]

Builds a terrain grid (grid x grid quads, displaced) with a weight-painted vertex group and a
face-corner color attribute, then times the add-on's phases around one real native sampler run:
  read        evaluated mesh + density -> numpy (vertex group, and separately color CORNER)
  write       the point-cloud mesh and its 7 attributes (foreach_set)
  node_tree   building the Geometry Nodes instancing tree + modifier
  check       counting the evaluated instances (apply refuses a result that shows fewer than
              its samples); includes Blender's first evaluation of the instances
  warm_read   reading a 100K result back for Re-scatter
The native sampler time and Blender's own depsgraph evaluation of the instances are reported
too but are not the add-on's overhead. Target: overhead < 1 s for 100K samples."""

import argparse
import json
import os
import platform
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "addon"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import capacity_scatter as cs  # noqa: E402


def parse():
    p = argparse.ArgumentParser(prog="addon_overhead.py")
    p.add_argument("--count", type=int, default=100000)
    p.add_argument("--grid", type=int, default=256)
    p.add_argument("--output", default=os.path.join(HERE, "results", "addon.json"))
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    return p.parse_args(argv)


def terrain(n, size=100.0):
    xs = np.linspace(-size / 2, size / 2, n + 1)
    X, Y = np.meshgrid(xs, xs)
    Z = 2.0 * np.sin(X / 9.0) * np.cos(Y / 7.0)
    verts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1).astype(np.float32)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    a = (j * (n + 1) + i).ravel()
    quads = np.stack([a, a + 1, a + n + 2, a + n + 1], 1).astype(np.int32)
    me = bpy.data.meshes.new("Terrain")
    me.vertices.add(len(verts))
    me.vertices.foreach_set("co", verts.ravel())
    me.loops.add(4 * len(quads))
    me.loops.foreach_set("vertex_index", quads.ravel())
    me.polygons.add(len(quads))
    me.polygons.foreach_set("loop_start", np.arange(0, 4 * len(quads), 4, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(len(quads), 4, np.int32))
    me.update(calc_edges=True)
    obj = bpy.data.objects.new("Terrain", me)
    bpy.context.scene.collection.objects.link(obj)
    r = np.hypot(verts[:, 0], verts[:, 1])
    w = np.clip(r / (size / 2), 0.1, 1.0)
    vg = obj.vertex_groups.new(name="density")
    for level in np.unique(np.round(w, 2)):
        idx = np.nonzero(np.round(w, 2) == level)[0]
        vg.add(idx.tolist(), float(level), "REPLACE")
    col = me.color_attributes.new("paint", "BYTE_COLOR", "CORNER")
    lv = quads.ravel()
    rgba = np.ones((len(lv), 4), np.float32)
    rgba[:, :3] = w[lv, None]
    col.data.foreach_set("color", rgba.ravel())
    return obj


def rock(name, size):
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=1, radius=size, location=(0, 0, -50))
    o = bpy.context.object
    o.name = name
    return o


def main():
    args = parse()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    cs.register()
    obj = terrain(args.grid)
    rocks = [rock("Rock%d" % k, 0.1 * (k + 1)) for k in range(3)]
    n = args.count
    counts = cs.scatter_spec.split_by_share(n, [6, 3, 1])
    specs = [cs.scatter_spec.GroupSpec(name=r.name, instance=r, count=c, capacity=float(4 ** k),
                                       scale_min=0.8, scale_max=1.2,
                                       scale_to_footprint=True)
             for k, (r, c) in enumerate(zip(rocks, counts))]
    dg = bpy.context.evaluated_depsgraph_get()

    t = time.perf_counter()
    job_c = cs.api.prepare(obj, depsgraph=dg, counts_total=None, specs=specs,
                           settings=cs.api.SamplerSettings(),
                           density=cs.api.density_spec(("COLOR", "paint")))
    read_color = time.perf_counter() - t
    del job_c

    t = time.perf_counter()
    job = cs.api.prepare(obj, depsgraph=dg, counts_total=None, specs=specs,
                         settings=cs.api.SamplerSettings(tolerance=1e-2, max_rounds=1,
                                                         randomness=False),
                         density=cs.api.density_spec(("VERTEX_GROUP", "density")))
    read_vgroup = time.perf_counter() - t

    job.run()
    job.raise_if_failed()
    pts = job.apply()

    t = time.perf_counter()
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    instances = cs.instancing.count_instances(pts, dg)
    depsgraph_eval = time.perf_counter() - t

    t = time.perf_counter()
    cs.instancing.read_points(pts)
    warm_read = time.perf_counter() - t

    tm = job.timings
    overhead = (read_vgroup + tm["write_points"] + tm["node_tree"] + tm["link"]
                + tm["check_instances"])
    out = {
        "blender": bpy.app.version_string,
        "platform": platform.platform(),
        "samples": n,
        "instances": instances,
        "surface_vertices": job.surface.n_vertices,
        "surface_triangles": job.surface.n_triangles,
        "seconds": {
            "read_vertex_group": read_vgroup,
            "read_color_corner": read_color,
            "write_points": tm["write_points"],
            "node_tree": tm["node_tree"],
            "link": tm["link"],
            "check_instances (includes Blender's first evaluation)": tm["check_instances"],
            "warm_start_read": warm_read,
            "native_sampler (not overhead)": tm["native"],
            "blender_instancing_eval (not overhead)": depsgraph_eval,
        },
        "addon_overhead_seconds": overhead,
        "load_average_1min": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
        "target_seconds": 1.0,
        "within_target": overhead < 1.0,
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as f:
        json.dump(out, f, indent=2)
    print(json.dumps(out, indent=2))
    print("wrote", os.path.abspath(args.output))
    if instances != n:
        raise SystemExit("expected %d instances, got %d" % (n, instances))


main()
