"""neighbour_bench.py -- the two neighbour sources of the RPD side by side: CGAL's 3D regular
triangulation and the kd-tree candidate rows (CAPSCATTER_NEIGHBOURS_*, diagram/candidate_neighbours.h).

usage: neighbour_bench.py [--counts 30000,100000] [--repeats R] [--sampler 10000]
                          [--output results/neighbours.json]

1. rpd: one evaluation (`capscatter_rpd_evaluate`, the C call only) of random sites (uniform by
   area, weights 0) on terrain_bench.py's flat, bumps, steep and cliffs height fields (131K
   triangles) and on bunny00, for each count, source and thread count (1, 2); each repeat runs
   one child process per source (CAPSCATTER_NEIGHBOURS is read once per process), the two
   alternating, each timing one evaluation per thread count after a warm-up; medians of R, the
   candidates' time over the triangulation's within a repeat, and the largest relative
   difference of the masses between the sources.
2. sampler (--sampler N, 0 to skip): `capscatter sample -n N --seed 1 --threads 1` on bumps and
   bunny00 with CAPSCATTER_NEIGHBOURS=triangulation then candidates (the library's whole run):
   library time, RPD evaluations, worst cell, peak memory.
The machine may be shared: every record carries the 1-minute load average before it."""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

import bench_common as bc
import terrain_bench as tb

SOURCES = ("triangulation", "candidates")
SURFACES = ("flat", "bumps", "steep", "cliffs", "bunny00")


def surface(name):
    if name in tb.TERRAINS:
        return tb.height_field(name)
    case = bc.Case(name, "uniform")
    return case.V, case.F


WORKER = r"""
import json, sys, numpy as np
sys.path.insert(0, sys.argv[1])
import bench_common as bc, rpd_bench, neighbour_bench as nb
name, n, threads, repeats = sys.argv[2], int(sys.argv[3]), [int(t) for t in sys.argv[4].split(",")], int(sys.argv[5])
V, F = nb.surface(name)
X = bc.sample_by_density(V, F, np.ones(len(V)), n, np.random.default_rng(7))
eng = rpd_bench.Engine(rpd_bench.load(), V, F)
_, masses, _ = eng.evaluate(X, 1)  # warm-up
np.save(sys.argv[6], masses)
print(json.dumps({t: [eng.evaluate(X, t)[0] for _ in range(repeats)] for t in threads}))
"""


def evaluate_in_child(name, n, source, repeats, masses_path):
    """Seconds of `repeats` evaluations per thread count in a process whose library uses
    `source` (CAPSCATTER_NEIGHBOURS is read once per process); the masses go to masses_path."""
    env = dict(os.environ, CAPSCATTER_NEIGHBOURS=source)
    out = subprocess.run([bc.PYTHON, "-c", WORKER, os.path.dirname(os.path.abspath(__file__)), name, str(n),
                          "1,2", str(repeats), masses_path], env=env, check=True, capture_output=True, text=True)
    return {int(t): ts for t, ts in json.loads(out.stdout.strip().splitlines()[-1]).items()}


def rpd_part(counts, repeats):
    cases = []
    os.makedirs(bc.TMP, exist_ok=True)
    for n in counts:
        for name in SURFACES:
            la = tb.load_average()
            times = {(s, t): [] for s in SOURCES for t in (1, 2)}
            masses = {}
            for _ in range(repeats):  # one child per source and repeat, alternating
                for s in SOURCES:
                    path = os.path.join(bc.TMP, f"neighbours_{s}.npy")
                    for t, ts in evaluate_in_child(name, n, s, 1, path).items():
                        times[(s, t)] += ts
                    masses[s] = np.load(path)
            diff = float(np.max(np.abs(masses["candidates"] - masses["triangulation"])
                                / np.maximum(masses["triangulation"], 1e-300)))
            for t in (1, 2):
                rt, cand = times[("triangulation", t)], times[("candidates", t)]
                rec = dict(surface=name, n=n, threads=t, load_average=la,
                           triangulation_seconds=float(np.median(rt)), candidates_seconds=float(np.median(cand)),
                           ratio=float(np.median([c / r for c, r in zip(cand, rt)])),
                           max_rel_mass_difference=diff, all=dict(triangulation=rt, candidates=cand))
                cases.append(rec)
                print(f"rpd {name:8s} n={n:<7} threads={t}  triangulation {rec['triangulation_seconds'] * 1e3:8.1f} ms"
                      f"  candidates {rec['candidates_seconds'] * 1e3:8.1f} ms  x{rec['ratio']:.2f}"
                      f"  (masses differ by {diff:.1e})", flush=True)
    return cases


def sampler_part(n):
    recs = []
    for name in ("bumps", "bunny00"):
        path = (tb.surface_file(name)[0] if name in tb.TERRAINS else bc.Case(name, "uniform").path)
        for source in SOURCES:
            out = os.path.join(bc.TMP, f"neighbours_{name}_{source}.ply")
            stats = out + ".json"
            env = dict(os.environ, CAPSCATTER_NEIGHBOURS=source)
            la = tb.load_average()
            res = bc.run_measured([bc.CLI, "sample", path, "-n", str(n), "--seed", "1", "--threads", "1",
                                   "-o", out, "--stats", stats], env=env)
            bc.check(res, f"sample {name} ({source})")
            st = json.load(open(stats))
            recs.append(dict(surface=name, n=n, source=source, load_average=la,
                             library_seconds=st["time_seconds"]["total"], rpd_evaluations=st["rpd_evaluations"],
                             max_rel_capacity_error=st["max_rel_capacity_error"], empty_cells=st["empty_cells"],
                             peak_rss_mb=res["peak_rss_mb"]))
            r = recs[-1]
            print(f"sample {name:8s} n={n} {source:13s} {r['library_seconds']:7.2f} s  {r['rpd_evaluations']} evaluations"
                  f"  worst cell {r['max_rel_capacity_error']:.1e}  {r['peak_rss_mb']:.0f} MB", flush=True)
    return recs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", default="30000,100000")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sampler", type=int, default=10000)
    ap.add_argument("--output", default=os.path.join(bc.RESULTS, "neighbours.json"))
    a = ap.parse_args()
    counts = [int(c) for c in a.counts.split(",") if c]
    record = dict(machine=bc.machine(), cpu_count=os.cpu_count(), repeats=a.repeats,
                  load_average_at_start=tb.load_average(),
                  rpd=rpd_part(counts, a.repeats),
                  sampler=sampler_part(a.sampler) if a.sampler > 0 else [])
    record["load_average_at_end"] = tb.load_average()
    bc.save_json(a.output, record)
    print("wrote", a.output)


if __name__ == "__main__":
    sys.exit(main())
