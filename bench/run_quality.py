"""run_quality.py -- the sampler against its peers on real meshes: time, peak memory and the
quality metrics of `capscatter metrics --json` for every (mesh, density, n, method).

usage: run_quality.py [--full] [--methods a,b,...] [--out FILE] [--seed S]
  quick (default): elk and bunny00, uniform and painted density, n = 1K and 10K
  --full:          elk, bunny00, armadillo, fandisk; n = 1K, 3K, 10K, 30K, 100K
Methods (each runs on its own; one failing does not stop the others, but the run then exits
non-zero and names it):
  ours           capscatter sample (randomness improvement on, default tolerance)
  ours_norandom  capscatter sample --no-randomness
  random         i.i.d. random points by density (peer_random.py)
  lloyd          Lloyd CVT, weights 0, 30 iterations (peer_lloyd.py)
  blender_random, blender_poisson
                 Blender Geometry Nodes "Distribute Points on Faces" (blender_distribute.py)
Results: bench/results/quality_{quick,full}.json; point files under bench/results/tmp/."""

import argparse
import json
import os
import shutil
import sys
import time

import numpy as np

import bench_common as bc

METHODS = ["ours", "ours_norandom", "random", "lloyd", "blender_random", "blender_poisson"]
LLOYD_ITERATIONS = 30


def run_method(method, case, n, seed, work):
    """Run one method; returns (record fields, samples path)."""
    tag = f"{case.tag}_{n}_{method}_s{seed}"
    out = os.path.join(work, tag)
    rec = {}
    if method in ("ours", "ours_norandom"):
        bc.require_cli("sample")
        ply, stats = out + ".ply", out + "_stats.json"
        cmd = [bc.CLI, "sample", case.path, "-n", n, "--seed", seed, "-o", ply, "--stats", stats,
               *case.density_args]
        if method == "ours_norandom":
            cmd.append("--no-randomness")
        r = bc.check(bc.run_measured(cmd), f"{method} on {case.tag} n={n}")
        rec.update(time=r["wall"], wall=r["wall"], peak_rss_mb=r["peak_rss_mb"])
        if os.path.exists(stats):
            with open(stats) as f:
                rec["stats"] = json.load(f)
        return rec, ply
    if method == "random":
        xyz, js = out + ".xyz", out + "_peer.json"
        r = bc.check(bc.run_measured([bc.PYTHON, os.path.join(bc.BENCH, "peer_random.py"), case.npz, n, seed,
                                      xyz, js]), f"random on {case.tag}")
    elif method == "lloyd":
        bc.require_cli("cells")
        xyz, js = out + ".xyz", out + "_peer.json"
        r = bc.check(bc.run_measured([bc.PYTHON, os.path.join(bc.BENCH, "peer_lloyd.py"), case.path, case.npz,
                                      n, seed, LLOYD_ITERATIONS, xyz, js, *case.density_args]),
                     f"lloyd on {case.tag}")
    elif method in ("blender_random", "blender_poisson"):
        blender = shutil.which("blender")
        if not blender:
            raise bc.BenchError("blender not found on PATH (Debian package 'blender')")
        xyz, js = out + ".xyz", out + "_peer.json"
        mode = method.split("_")[1]
        r = bc.check(bc.run_measured([blender, "-b", "--factory-startup", "--python",
                                      os.path.join(bc.BENCH, "blender_distribute.py"), "--", case.npz,
                                      mode, n, xyz, js, "--seed", seed]), f"{method} on {case.tag}")
    else:
        raise bc.BenchError(f"unknown method {method}")
    with open(js) as f:
        peer = json.load(f)
    rec.update(time=peer.pop("time"), wall=r["wall"], peak_rss_mb=r["peak_rss_mb"], peer=peer)
    return rec, xyz


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out")
    ap.add_argument("--meshes", help="comma-separated CGAL mesh names (overrides the set)")
    ap.add_argument("--counts", help="comma-separated sample counts (overrides the set)")
    args = ap.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    for m in methods:
        if m not in METHODS:
            sys.exit(f"run_quality: unknown method '{m}' (known: {', '.join(METHODS)})")
    if args.full:
        meshes, counts, mode = ["elk", "bunny00", "armadillo", "fandisk"], [1000, 3000, 10000, 30000, 100000], "full"
    else:
        meshes, counts, mode = ["elk", "bunny00"], [1000, 10000], "quick"
    if args.meshes:
        meshes = args.meshes.split(",")
    if args.counts:
        counts = [int(c) for c in args.counts.split(",")]
    out_path = args.out or os.path.join(bc.RESULTS, f"quality_{mode}.json")
    bc.require_cli("metrics")
    work = os.path.join(bc.TMP, "quality")
    os.makedirs(work, exist_ok=True)
    commit = bc.git_commit()
    records, failures = [], []
    # keep earlier records this run does not redo (so one method or mesh can be rerun alone)
    if os.path.exists(out_path):
        with open(out_path) as f:
            old = json.load(f)
        records = [r for r in old.get("records", [])
                   if not (r["method"] in methods and r["mesh"] in meshes and r["n"] in counts)]
    for mesh in meshes:
        for density in ("uniform", "painted"):
            case = bc.Case(mesh, density)
            for n in counts:
                for method in methods:
                    t0 = time.perf_counter()
                    base = dict(mesh=mesh, density=density, n=n, method=method, seed=args.seed,
                                triangles=int(len(case.F)), commit=commit,
                                load_average=os.getloadavg()[0],  # other jobs skew the times
                                measured_at=time.strftime("%Y-%m-%d %H:%M:%S"))
                    try:
                        rec, samples = run_method(method, case, n, args.seed, work)
                        m = bc.metrics(case, samples)
                        rec["metrics"] = m
                        rec["samples"] = os.path.relpath(samples, bc.REPO)
                        base.update(rec)
                        print(f"{case.tag:>18} n={n:<6} {method:<16} time {rec['time']:8.3f}s  "
                              f"peak {rec['peak_rss_mb']:7.1f} MB  max err {m['max_rel_capacity_error']:.2e}  "
                              f"dmin {m['delta_min']:.3f}  v6 {m['valence_percent'].get('6', 0):5.1f}%",
                              flush=True)
                    except (bc.BenchError, OSError, ValueError, KeyError) as e:
                        base["error"] = str(e)
                        failures.append(f"{method} on {case.tag} n={n}: {e}")
                        print(f"{case.tag:>18} n={n:<6} {method:<16} FAILED: {e}", flush=True)
                    base["bench_seconds"] = time.perf_counter() - t0
                    records.append(base)
                    bc.save_json(out_path, dict(machine=bc.machine(), commit=commit, mode=mode,
                                                lloyd_iterations=LLOYD_ITERATIONS, records=records,
                                                command=" ".join(["bench/run_quality.py", *sys.argv[1:]])))
    if failures:
        print("\nrun_quality: FAILED runs:\n  " + "\n  ".join(failures), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
