#!/usr/bin/env python3
"""Live painting: the native time of the warm-started re-scatter that follows a local brush
stroke on the density, at 10K and 100K samples (goals 200 ms and 1.5 s).

    /usr/bin/python3 bench/live_bench.py [--counts 10000,100000] [--grid 256] [--repeat 3]
        [--output bench/results/live.json]

The surface is the add-on benchmark's terrain (grid x grid quads, 100 x 100 units, displaced),
uniform density, one group, the add-on's default options, through the add-on's own ctypes
binding (addon/capacity_scatter/native.py) with $CAPSCATTER_BUILD's library, as the add-on's
Live mode calls it:
1. a cold scatter (not timed against a goal);
2. a stroke: the density times 1 - 0.5 (1 - (r / R)^2)^2 within R = 5 units of a point
   (a smooth brush dab covering 0.8% of the surface);
3. the re-scatter warm-started from the cold result with its triangles and barycentrics
   (capscatter_sample_located: the samples are placed without a search), timed around the C
   call, best of --repeat runs.
Also recorded: RPD evaluations (of the final weight solve among them), the samples the warm
start relaxed, the chunks of triangles its evaluations re-clipped and kept (RpdClipCache), how
its triangulations were obtained, the sampler's own time split, the worst relative cell error,
and how far the samples moved outside the stroke (beyond R + 3 spacings), in spacings. Wall-clock figures: on a shared
machine they vary with its load (the 1-minute load average is recorded before each run)."""

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

from progress_bench import HERE, native, terrain   # the add-on's binding, without bpy

CENTER = np.array([12.0, -7.0])
RADIUS = 5.0
GOALS = {10000: 0.2, 100000: 1.5}


def stroke(vertices, density):
    """The density after one brush dab (see the module's docstring)."""
    r = np.linalg.norm(vertices[:, :2] - CENTER, axis=1) / RADIUS
    fall = np.where(r < 1.0, (1.0 - np.minimum(r, 1.0) ** 2) ** 2, 0.0)
    return density * (1.0 - 0.5 * fall)


def load_average():
    return round(os.getloadavg()[0], 2)


def case(V, T, n, repeat):
    density = np.ones(len(V))
    before = native.Mesh(V, T, density)
    load_cold = load_average()
    t = time.perf_counter()
    cold = native.sample(before, [n], seed=1)
    cold_seconds = time.perf_counter() - t
    before.close()
    after = native.Mesh(V, T, stroke(V, density))
    runs = []
    try:
        for _ in range(repeat):
            load = load_average()
            t = time.perf_counter()
            warm = native.sample(after, [n], init_positions=cold.positions,
                                 init_weights=cold.weights, init_groups=cold.groups,
                                 init_faces=cold.faces, init_barycentric=cold.barycentric,
                                 seed=1)
            runs.append((time.perf_counter() - t, load, warm))
    finally:
        after.close()
    seconds, load, warm = min(runs, key=lambda r: r[0])
    spacing = np.sqrt(2.0 * (100.0 * 100.0 / n) / np.sqrt(3.0))
    far = np.linalg.norm(cold.positions[:, :2] - CENTER, axis=1) > RADIUS + 3.0 * spacing
    moved = np.linalg.norm(warm.positions - cold.positions, axis=1) / spacing
    rel = np.abs(warm.masses - warm.capacities) / warm.capacities
    return {
        "samples": n,
        "goal_seconds": GOALS.get(n),
        "native_seconds": seconds,
        "native_seconds_all": [r[0] for r in runs],
        "load_average_1min": load,
        "cold_seconds": cold_seconds,
        "cold_load_average_1min": load_cold,
        "rpd_evaluations": warm.stats.get("rpd_evaluations"),
        "final_solve_evaluations": warm.stats.get("final_solve_evaluations"),
        "warm_relaxed_samples": warm.stats.get("warm_relaxed_samples"),
        "chunks_clipped": warm.stats.get("chunks_clipped"),
        "chunks_kept": warm.stats.get("chunks_kept"),
        "triangulations": {k: warm.stats.get("triangulations_" + k)
                           for k in ("built", "reused", "repaired", "moved")},
        "time_seconds": warm.stats.get("time_seconds"),
        "worst_rel_cell_error": float(rel.max()),
        "far_median_moved_spacings": float(np.median(moved[far])),
        "far_max_moved_spacings": float(moved[far].max()),
        "stroke_samples": int((~far).sum()),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--counts", default="10000,100000")
    p.add_argument("--grid", type=int, default=256)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--output", default=os.path.join(HERE, "results", "live.json"))
    args = p.parse_args()
    if native.load() is None:
        sys.exit("live_bench: %s" % native.load_error())
    V, T = terrain(args.grid)
    out = {"platform": platform.platform(), "cpus": os.cpu_count(), "triangles": len(T),
           "stroke": {"center": CENTER.tolist(), "radius": RADIUS, "strength": 0.5},
           "cases": []}
    for n in [int(c) for c in args.counts.split(",")]:
        res = case(V, T, n, args.repeat)
        print(json.dumps(res), flush=True)
        out["cases"].append(res)
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    with open(args.output, "w") as f:
        json.dump(out, f, indent=1)
    print("live_bench: wrote %s" % args.output)


if __name__ == "__main__":
    main()
