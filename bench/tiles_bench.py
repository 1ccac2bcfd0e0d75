"""tiles_bench.py -- tiled scatters on Dask (addon/capscatter_tiles): time and peak memory per
worker for 1 and 2 LocalCluster workers, sweeps, and seam quality against tile interiors.

usage: build/tiles-venv/bin/python bench/tiles_bench.py [--n 100000] [--tiles 4x4]
           [--grid 400] [--workers 1,2] [--global-check] [--single] [--out FILE]

The terrain is a height field of grid x grid quads over a 1 km square (sum of sines, heights
up to 60 m), density 1, one group. Seam quality compares two families of bands of the same
shape, 3 spacings wide: along the tile cuts ("seams") and along the tiles' centre lines
("interiors", where no cut ever was; where a seam band crosses a centre band its samples
count in both): delta_min (smallest pair distance / hexagonal spacing),
the largest relative capacity error of their cells, and the pair correlation function g(r)
(bench/pcf.py's estimator on the band's points, the band's area from its share of the samples;
both families have the same edge effects, so their g(r) compare directly). Every run's bytes
are compared across worker counts. With --single the same scatter runs on one machine too
(`capscatter sample`, 2 threads, same terrain; wall time and peak memory by GNU time). Writes bench/results/tiles.json and prints the markdown
table of bench/README.md."""

import argparse
import json
import logging
import math
import os
import resource
import sys
import time

import numpy as np

BENCH = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(BENCH)
sys.path.insert(0, os.path.join(REPO, "addon"))

from capscatter_tiles import files, run_tiles  # noqa: E402
from capscatter_tiles import plan as tile_plan  # noqa: E402
from capscatter_tiles.binding import native  # noqa: E402

import bench_common as bc  # noqa: E402  (the CLI's path and run_measured: time and peak memory)
import pcf as pcf_mod  # noqa: E402  (bench/pcf.py: pair distances and the PCF estimator)


def terrain(grid, size=1000.0):
    xs = np.linspace(0.0, size, grid + 1)
    X, Y = np.meshgrid(xs, xs)
    Z = (30 * np.sin(X / 90.0) * np.cos(Y / 130.0) + 20 * np.sin((X + 2 * Y) / 47.0)
         + 10 * np.cos((3 * X - Y) / 31.0))
    V = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    i, j = np.meshgrid(np.arange(grid), np.arange(grid))
    a = (j * (grid + 1) + i).ravel()
    F = np.concatenate([np.c_[a, a + 1, a + grid + 2], np.c_[a, a + grid + 2, a + grid + 1]])
    return V, F.astype(np.int32)


def bands(xy, lines_x, lines_y, width):
    """Flags of the points within width / 2 of any of the vertical lines x = c (c in lines_x,
    each over its y range) or horizontal ones."""
    near = np.zeros(len(xy), bool)
    for c, (y0, y1) in lines_x:
        near |= (np.abs(xy[:, 0] - c) < width / 2) & (xy[:, 1] >= y0) & (xy[:, 1] < y1)
    for c, (x0, x1) in lines_y:
        near |= (np.abs(xy[:, 1] - c) < width / 2) & (xy[:, 0] >= x0) & (xy[:, 0] < x1)
    return near


def seam_and_centre_lines(plan):
    """The tile cuts (finite ones) and the tiles' centre lines, each with its extent."""
    xmin, xmax, ymin, ymax = plan.bbox
    C, R = plan.shape
    clamp = lambda v, lo, hi: min(max(v, lo), hi)
    seams_x, seams_y, mid_x, mid_y = [], [], [], []
    for c in range(C):
        x0, x1 = clamp(plan.columns[c], xmin, xmax), clamp(plan.columns[c + 1], xmin, xmax)
        mid_x.append((0.5 * (x0 + x1), (ymin, ymax)))
        if c > 0:
            seams_x.append((x0, (ymin, ymax)))
        for r in range(R):
            y0, y1 = clamp(plan.rows[c][r], ymin, ymax), clamp(plan.rows[c][r + 1], ymin, ymax)
            mid_y.append((0.5 * (y0 + y1), (x0, x1)))
            if r > 0:
                seams_y.append((y0, (x0, x1)))
    return (seams_x, seams_y), (mid_x, mid_y)


def band_quality(P, masses, targets, flags, area_per_sample, spacing):
    pts = P[flags]
    d = pcf_mod.pair_distances(pts, 1.5 * spacing)
    r, g = pcf_mod.pcf(pts, area_per_sample * len(pts))
    return {"samples": int(flags.sum()), "delta_min": float(d.min() / spacing) if len(d) else None,
            "max_rel_capacity_error": float(np.max(np.abs(masses[flags] - targets[flags]) / targets[flags])),
            "pcf_r": r.tolist(), "pcf_g": g.tolist(), "pcf_peak": float(g.max()),
            "pcf_peak_r": float(r[np.argmax(g)])}


def seam_quality(V, F, n, columns, rows, result, global_check):
    """The seam bands against the centre-line bands (module notes), and with global_check the
    diagram of all samples on the whole surface: the fields of the record."""
    record = {}
    mesh = native().Mesh(V, F)
    area, mass = mesh.measure()
    xs, ys = V[:, 0], V[:, 1]
    plan = tile_plan.plan_tiles(mesh, (xs.min(), xs.max(), ys.min(), ys.max()), np.array([n]),
                                np.array([1.0]), columns, rows)
    spacing = math.sqrt(2 * area / (math.sqrt(3) * n))
    P = result.positions
    masses = result.masses
    if global_check:
        masses = mesh.rpd(P, result.weights)[0]
        record["global_max_rel_capacity_error"] = float(np.max(np.abs(masses - result.capacities) / result.capacities))
        record["global_vs_check_max_rel_difference"] = float(np.max(np.abs(masses - result.masses) / result.capacities))
    (sx, sy), (mx, my) = seam_and_centre_lines(plan)
    width = 3 * spacing
    record["seams"] = band_quality(P, masses, result.capacities, bands(P[:, :2], sx, sy, width), area / n, spacing)
    record["interiors"] = band_quality(P, masses, result.capacities, bands(P[:, :2], mx, my, width), area / n, spacing)
    gs, gi = np.array(record["seams"]["pcf_g"]), np.array(record["interiors"]["pcf_g"])
    r = np.array(record["seams"]["pcf_r"])
    sel = r >= 0.5
    record["pcf_max_abs_difference"] = float(np.max(np.abs(gs[sel] - gi[sel])))
    record["pcf_l1_relative_difference"] = float(np.abs(gs[sel] - gi[sel]).sum() / np.abs(gi[sel]).sum())
    return record


def single_machine(V, F, n, grid):
    """The same scatter by `capscatter sample` on this machine (2 threads): wall time, peak
    memory, the library's own time and worst cell."""
    bc.require_cli("sample")
    case = bc.Case("tiles_terrain_%d" % grid, "uniform", V, F)
    out = os.path.join(bc.TMP, "tiles_single_%d.ply" % n)
    stats = out + ".json"
    load = os.getloadavg()[0]
    r = bc.check(bc.run_measured([bc.CLI, "sample", case.path, "-n", n, "--threads", 2, "-o", out,
                                  "--stats", stats], timeout=4 * 3600), "capscatter sample n=%d" % n)
    with open(stats) as f:
        st = json.load(f)
    os.remove(out)
    os.remove(stats)
    rec = {"wall_seconds": r["wall"], "peak_mb": r["peak_rss_mb"], "library_seconds": st["time_seconds"]["total"],
           "time_seconds": st["time_seconds"], "rpd_evaluations": st["rpd_evaluations"],
           "max_rel_capacity_error": st["max_rel_capacity_error"], "empty_cells": st["empty_cells"],
           "load_average_start": load}
    print("one machine (capscatter sample, 2 threads): %.1f s, %.0f MB" % (rec["wall_seconds"], rec["peak_mb"]),
          flush=True)
    return rec


class _ClockHandler(logging.Handler):
    """The runner's log lines (each check's largest error) on stderr, timed like the phases."""

    def __init__(self, started):
        super().__init__()
        self.started = started

    def emit(self, record):
        print("[%8.1f s] %s" % (time.perf_counter() - self.started, record.getMessage()),
              file=sys.stderr, flush=True)


def phase_clock(started):
    """A progress callback for run_tiles that prints each phase as it starts (stderr) and the
    list it records them in: [name, seconds since ``started``, tasks]; the runner's log is
    printed the same way."""
    phases = []
    logger = logging.getLogger("capscatter_tiles")
    for old in [h for h in logger.handlers if isinstance(h, _ClockHandler)]:
        logger.removeHandler(old)
    logger.addHandler(_ClockHandler(started))
    logger.setLevel(logging.INFO)

    def progress(phase, window, done, total):
        if window is None:
            phases.append([phase, time.perf_counter() - started, total])
            print("[%8.1f s] %s: %d tasks" % (phases[-1][1], phase, total), file=sys.stderr, flush=True)
        return False

    return progress, phases


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--tiles", default="4x4")
    ap.add_argument("--grid", type=int, default=400)
    ap.add_argument("--workers", default="1,2", help="worker counts of the tiled runs ('' for none)")
    ap.add_argument("--global-check", action="store_true",
                    help="also evaluate the diagram of all samples on the whole surface here")
    ap.add_argument("--seam-rounds", type=int, default=None,
                    help="run_tiles' seam_rounds (default: run_tiles' own)")
    ap.add_argument("--single", action="store_true",
                    help="also the same scatter on one machine (capscatter sample, 2 threads)")
    ap.add_argument("--out", default=os.path.join(BENCH, "results", "tiles.json"))
    a = ap.parse_args()
    columns, rows = (int(v) for v in a.tiles.lower().split("x"))
    V, F = terrain(a.grid)
    record = {"n": a.n, "tiles": [columns, rows], "grid": a.grid, "seam_rounds": a.seam_rounds, "triangles": len(F),
              "load_average_start": os.getloadavg()[0], "machine": os.uname().nodename,
              "cpu_count": os.cpu_count(), "runs": []}
    if a.single:
        record["single_machine"] = single_machine(V, F, a.n, a.grid)
    outputs = []
    for workers in (int(w) for w in a.workers.split(",") if w):
        t0 = time.perf_counter()
        extra = {} if a.seam_rounds is None else {"seam_rounds": a.seam_rounds}
        progress, phases = phase_clock(t0)
        result = run_tiles(V, F, [a.n], tiles=(columns, rows), workers=workers, progress=progress, **extra)
        wall = time.perf_counter() - t0
        per = {}
        for t in result.stats["tasks"]:
            w = per.setdefault(t["pid"], {"seconds": 0.0, "tasks": 0, "peak_mb": 0.0})
            w["seconds"] += t["seconds"]
            w["tasks"] += 1
            w["peak_mb"] = max(w["peak_mb"], t["peak_kb"] / 1024.0)
        outputs.append(files.sample_ply_bytes(result))
        record["runs"].append({"workers": workers, "wall_seconds": wall, "workers_used": list(per.values()),
                               "sweep_errors": result.stats["sweep_errors"], "phases": phases,
                               "client_peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                               "load_average_end": os.getloadavg()[0]})
        print("workers %d: %.1f s, sweeps %d, errors %s" % (workers, wall, len(result.stats["sweep_errors"]) - 1,
                                                           ", ".join("%.2g" % e for e in result.stats["sweep_errors"])),
              flush=True)
    if outputs:
        record["same_bytes_for_all_worker_counts"] = all(o == outputs[0] for o in outputs)
        record.update(seam_quality(V, F, a.n, columns, rows, result, a.global_check))
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(record, f, indent=1)
    print(markdown(record))


def markdown(rec):
    lines = ["n = %d on a %d-triangle terrain, %d x %d tiles; load average %.1f at the start (2 cores, "
             "shared: wall times are noisy)" % (rec["n"], rec["triangles"], rec["tiles"][0], rec["tiles"][1],
                                                 rec["load_average_start"])]
    if rec["runs"]:
        lines += ["", "| workers | wall | sweeps | per worker: task time, peak memory | same bytes |",
                  "|---:|---:|---:|---|---|"]
    same = ("one run" if len(rec["runs"]) < 2
            else "yes" if rec.get("same_bytes_for_all_worker_counts") else "NO")
    for run in rec["runs"]:
        per = "; ".join("%.0f s, %.0f MB" % (w["seconds"], w["peak_mb"]) for w in run["workers_used"])
        lines.append("| %d | %.0f s | %d | %s | %s |" % (run["workers"], run["wall_seconds"], len(run["sweep_errors"]) - 1,
                                                      per, same))
    if "single_machine" in rec:
        s = rec["single_machine"]
        lines += ["", "One machine (`capscatter sample`, 2 threads, the same terrain): %.0f s, peak %.0f MB, "
                  "worst cell %.1e." % (s["wall_seconds"], s["peak_mb"], s["max_rel_capacity_error"])]
    if not rec["runs"]:
        return "\n".join(lines)
    lines += ["", "| band (3 spacings wide) | samples | delta_min | max rel. capacity error | PCF peak (at r) |",
              "|---|---:|---:|---:|---:|"]
    for key, label in (("seams", "along the tile cuts"), ("interiors", "along the tile centre lines")):
        b = rec[key]
        lines.append("| %s | %d | %.3f | %.1e | %.3f (%.2f) |" % (label, b["samples"], b["delta_min"],
                                                                b["max_rel_capacity_error"], b["pcf_peak"], b["pcf_peak_r"]))
    lines.append("")
    lines.append("PCF difference seams vs interiors for r >= 0.5 spacings: max |dg| %.3f, L1 relative %.1f%%."
                 % (rec["pcf_max_abs_difference"], 100 * rec["pcf_l1_relative_difference"]))
    if "global_max_rel_capacity_error" in rec:
        lines.append("Diagram of all samples on the whole surface: max rel. capacity error %.1e (per-tile check "
                     "differs by %.1e)." % (rec["global_max_rel_capacity_error"], rec["global_vs_check_max_rel_difference"]))
    return "\n".join(lines)


if __name__ == "__main__":
    main()
