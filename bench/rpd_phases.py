"""rpd_phases.py -- where one restricted power diagram evaluation spends its time, phase by phase.

usage: rpd_phases.py [--repeats R]
Runs capscatter_rpd_hessian (the full evaluation) on bunny00 (75K triangles) with 10K and 100K
random sites on the surface (weights 0), on all cores and on 1 thread, with CAPSCATTER_TRACE=1
so the library prints the time of each phase to stderr (native/src/base/trace.h), in a child process
per case. Reports the median over R evaluations (after one warm-up) of each phase and writes
bench/results/rpd_phases.json. The "CGAL insertion" phase is CGAL's Regular_triangulation_3
range insertion alone (sequential): it bounds from below what any evaluation built on it can
cost on this machine."""

import argparse
import json
import os
import re
import subprocess
import sys

import numpy as np

import bench_common as bc

CHILD = r"""
import sys, numpy as np
sys.path.insert(0, {bench!r})
import bench_common as bc, rpd_bench as rb
lib = rb.load()
V, F = bc.ref.read_off(bc.mesh_file("bunny00"))
eng = rb.Engine(lib, V, F)
X = bc.sample_by_density(V, F, np.ones(len(V)), {n}, np.random.default_rng(42))
cap = max(16 * len(X), eng.pair_count(X))
for r in range({repeats} + 1):
    t, _ = eng.hessian(X, {threads}, cap)
    print("[capscatter] total: %.3f ms" % (t * 1e3), file=sys.stderr, flush=True)
    print("[capscatter] ---", file=sys.stderr, flush=True)
"""


def run_case(n, threads, repeats):
    env = dict(os.environ, CAPSCATTER_TRACE="1")
    code = CHILD.format(bench=bc.BENCH, n=n, threads=threads, repeats=repeats)
    p = subprocess.run([bc.PYTHON, "-c", code], capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise bc.BenchError(p.stderr.strip().splitlines()[-1] if p.stderr else "child failed")
    runs, cur = [], {}
    for line in p.stderr.splitlines():
        if line.strip() == "[capscatter] ---":
            runs.append(cur)
            cur = {}
            continue
        m = re.match(r"\[capscatter\] rpd: (.*): ([0-9.]+) ms|\[capscatter\] (total): ([0-9.]+) ms", line)
        if m:
            name, ms = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
            cur[name] = cur.get(name, 0.0) + float(ms)
    runs = runs[1:]  # drop the warm-up
    phases = sorted({k for r in runs for k in r})
    return {k: float(np.median([r.get(k, 0.0) for r in runs])) for k in phases}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    out = dict(machine=bc.machine(), mesh="bunny00", repeats=args.repeats, cases=[])
    for n in (10_000, 100_000):
        for threads in (0, 1):
            ph = run_case(n, threads, args.repeats)
            out["cases"].append(dict(n=n, threads=threads if threads else os.cpu_count(), phases_ms=ph,
                                     load_average=os.getloadavg()[0]))
            print(f"n={n:<7} threads={threads if threads else os.cpu_count()}  " +
                  "  ".join(f"{k} {v:.1f}" for k, v in ph.items()), flush=True)
    bc.save_json(os.path.join(bc.RESULTS, "rpd_phases.json"), out)


if __name__ == "__main__":
    try:
        main()
    except bc.BenchError as e:
        sys.exit(f"rpd_phases: error: {e}")
