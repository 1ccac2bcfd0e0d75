"""blender_distribute.py -- Blender's own Geometry Nodes "Distribute Points on Faces" as a peer.

Run:  blender -b --factory-startup --python bench/blender_distribute.py -- \
          MESH.npz MODE N OUT.xyz OUT.json [--seed S]
  MESH.npz  arrays V [nv,3], F [nf,3], rho [nv] (density; all ones for uniform)
  MODE      random | poisson
  N         the target count

The node tree is  Mesh -> Distribute Points on Faces -> Points to Vertices -> output, with the
density read from the vertex attribute "density" (Named Attribute node):
  random:  Density = s * density; s is tuned by bisection (fixed seed) so that the count hits N
           (the count of a random distribution is itself random; the tuning makes counts equal).
  poisson: Density Max = 20 N / (integral of the normalized density), Density Factor =
           density / max(density), Distance Min tuned by bisection to reach N.
Time is that of the node tree evaluation alone at the final parameters (median of 3 depsgraph
evaluations with different seeds' caches invalidated); the bisection and Blender's start-up
are reported separately. OUT.xyz gets the points, OUT.json the numbers.
"""

import json
import sys
import time

import bpy
import numpy as np


def main(argv):
    mesh_path, mode, n, out_xyz, out_json = argv[:5]
    n = int(n)
    seed = 0
    if "--seed" in argv:
        seed = int(argv[argv.index("--seed") + 1])
    d = np.load(mesh_path)
    V, F, rho = d["V"].astype(np.float64), d["F"].astype(np.int64), d["rho"].astype(np.float64)

    t_setup = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    me = bpy.data.meshes.new("surface")
    me.vertices.add(len(V))
    me.vertices.foreach_set("co", V.astype(np.float32).ravel())
    me.loops.add(3 * len(F))
    me.loops.foreach_set("vertex_index", F.astype(np.int32).ravel())
    me.polygons.add(len(F))
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * len(F), 3, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(len(F), 3, dtype=np.int32))
    me.update(calc_edges=True)
    attr = me.attributes.new("density", "FLOAT", "POINT")
    attr.data.foreach_set("value", rho.astype(np.float32))
    obj = bpy.data.objects.new("surface", me)
    bpy.context.scene.collection.objects.link(obj)

    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    areas = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    mass = float((areas * rho[F].mean(axis=1)).sum())
    rmax = float(rho.max())

    ng = bpy.data.node_groups.new("distribute", "GeometryNodeTree")
    ng.inputs.new("NodeSocketGeometry", "Geometry")
    ng.outputs.new("NodeSocketGeometry", "Geometry")
    gin = ng.nodes.new("NodeGroupInput")
    gout = ng.nodes.new("NodeGroupOutput")
    dist = ng.nodes.new("GeometryNodeDistributePointsOnFaces")
    dist.distribute_method = "RANDOM" if mode == "random" else "POISSON"
    p2v = ng.nodes.new("GeometryNodePointsToVertices")
    named = ng.nodes.new("GeometryNodeInputNamedAttribute")
    named.data_type = "FLOAT"
    named.inputs["Name"].default_value = "density"
    mul = ng.nodes.new("ShaderNodeMath")
    mul.operation = "MULTIPLY"
    named_out = [s for s in named.outputs if s.type == "VALUE"][0]
    ng.links.new(named_out, mul.inputs[0])
    ng.links.new(gin.outputs[0], dist.inputs["Mesh"])
    if mode == "random":
        ng.links.new(mul.outputs[0], dist.inputs["Density"])
    else:
        mul.inputs[1].default_value = 1.0 / rmax
        ng.links.new(mul.outputs[0], dist.inputs["Density Factor"])
        dist.inputs["Density Max"].default_value = 20.0 * n / (mass / rmax)
    dist.inputs["Seed"].default_value = seed
    ng.links.new(dist.outputs["Points"], p2v.inputs["Points"])
    ng.links.new(p2v.outputs[0], gout.inputs[0])
    mod = obj.modifiers.new("distribute", "NODES")
    mod.node_group = ng
    setup = time.perf_counter() - t_setup

    def evaluate(value):
        if mode == "random":
            mul.inputs[1].default_value = value
        else:
            dist.inputs["Distance Min"].default_value = value
        t0 = time.perf_counter()
        dg = bpy.context.evaluated_depsgraph_get()  # evaluates the tagged modifier
        dg.update()
        ev = obj.evaluated_get(dg)
        count = len(ev.data.vertices)
        return count, time.perf_counter() - t0, ev

    # Bisection on the parameter; count decreases with Distance Min, increases with Density.
    t_bis = time.perf_counter()
    if mode == "random":
        lo, hi = 0.25 * n / mass, 4.0 * n / mass  # count(lo) < n < count(hi) (almost surely)
        increasing = True
    else:
        spacing = float(np.sqrt(2 * areas.sum() / (np.sqrt(3) * n)))
        lo, hi = 0.05 * spacing, 2.0 * spacing
        increasing = False
    best = None
    for it in range(60):
        mid = 0.5 * (lo + hi)
        count, _, _ = evaluate(mid)
        if best is None or abs(count - n) < abs(best[1] - n):
            best = (mid, count)
        if count == n:
            break
        if (count < n) == increasing:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * max(abs(hi), 1e-300):
            break
    bisection = time.perf_counter() - t_bis
    value = best[0]
    times = []
    for rep in range(3):
        # invalidate the modifier's cache by toggling the parameter, then time the evaluation
        evaluate(value * (1.001 if rep % 2 == 0 else 0.999))
        count, dt, ev = evaluate(value)
        times.append(dt)
    pts = np.empty(3 * count, dtype=np.float32)
    ev.data.vertices.foreach_get("co", pts)
    np.savetxt(out_xyz, pts.reshape(-1, 3).astype(np.float64), fmt="%.9g")
    with open(out_json, "w") as f:
        json.dump(dict(mode=mode, target=n, count=int(count), parameter=value,
                       time=float(np.median(times)), times=times, bisection_time=bisection,
                       bisection_iterations=it + 1, setup_time=setup,
                       blender=bpy.app.version_string), f, indent=1)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:])
