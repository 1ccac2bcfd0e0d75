"""terrain_bench.py -- speed where artists scatter: height fields, 1 vs 2 threads, a busy core.

usage: terrain_bench.py [--counts 10000,100000] [--terrains flat,gentle,...] [--million]
                        [--rpd-only | --sampler-only] [--repeats R] [--output results/terrain.json]

Terrains are height fields of this script's own making on a square 100 m wide (`height`):
flat, gentle (1 m, 50 m waves), bumps (3 m, ~50 m: the add-on benchmark's terrain), ripples
(0.5 m, 6 m waves), steep (15 m, 25 m waves) and cliffs (three 8 m steps 1 m wide on gentle
ground), each on a 257 x 257 grid (131K triangles); `bumps` also on a 708 x 708 grid (1M
triangles, `bumps_1m`).
1. rpd: one restricted power diagram evaluation (`capscatter_rpd_evaluate`, ctypes, the C call
   only) of random sites on each 131K-triangle terrain (uniform by area, weights 0), 30K and
   100K sites, 1 and 2 threads, median of R; every (terrain, threads) in turn within a repeat
   (interleaved), with its ratio to the flat grid of the same repeat; then on `bumps` 1 and 2
   threads while a CPU-bound competing process (a Python busy loop pinned to the last core) runs.
2. sampler: `capscatter sample -n N --seed 1 --threads T` (N in --counts) on every terrain,
   bunny00 and elk: wall time, the library's total, RPD evaluations, peak resident memory (GNU
   time), worst cell, empty cells; 1 and 2 threads run back to back (a count above what the
   sampler accepts on a mesh, 16 samples per triangle and at least 65536, is skipped: elk at
   100K). On `bumps` and bunny00 also
   under contention: a CPU-bound competing process (a Python busy loop pinned to the last core)
   runs during both the 1- and 2-thread runs. `--million` adds 1M samples on bumps_1m (2 threads).
`--sampler-only` takes the sampler part again and keeps the RPD part of --output (recorded under
`sampler_rerun` with its date, commit and load), for a change that touches the sampler only.
The machine may be shared: every record carries the 1-minute load average before it; wall-clock
figures are noisy, ratios within one repeat less so."""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

import bench_common as bc
import rpd_bench

TERRAINS = {
    "flat": lambda x, y: 0.0 * x,
    "gentle": lambda x, y: 1.0 * np.sin(2 * np.pi * x / 50) * np.cos(2 * np.pi * y / 50),
    "bumps": lambda x, y: 3.0 * np.sin(x / 7) * np.cos(y / 9),
    "ripples": lambda x, y: 0.5 * np.sin(2 * np.pi * x / 6) * np.cos(2 * np.pi * y / 6),
    "steep": lambda x, y: 15.0 * np.sin(2 * np.pi * x / 25) * np.cos(2 * np.pi * y / 25),
    "cliffs": lambda x, y: (1.0 * np.sin(2 * np.pi * x / 50) * np.cos(2 * np.pi * y / 50)
                            + sum(4.0 * np.tanh((x - c) / 0.5) for c in (-25.0, 0.0, 25.0))),
}
WIDTH = 100.0
GRID = 257
GRID_1M = 708  # 2 x 707^2 = 999,698 triangles


def height_field(name, g=GRID):
    """The terrain `name` on a g x g vertex grid over [-50, 50]^2 m (two triangles per quad)."""
    xs = np.linspace(-WIDTH / 2, WIDTH / 2, g)
    X, Y = np.meshgrid(xs, xs)
    V = np.c_[X.ravel(), Y.ravel(), TERRAINS[name](X, Y).ravel()]
    j, i = np.mgrid[0:g - 1, 0:g - 1]
    a = (j * g + i).ravel()
    F = np.concatenate([np.c_[a, a + 1, a + g + 1], np.c_[a, a + g + 1, a + g]])
    return V, F.astype(np.int32)


def load_average():
    return round(os.getloadavg()[0], 2)


class Competitor:
    """A CPU-bound process (busy loop) pinned to the last core while the context is open."""

    def __enter__(self):
        core = {os.cpu_count() - 1}
        self.p = subprocess.Popen([bc.PYTHON, "-c", "while True: pass"],
                                  preexec_fn=lambda: os.sched_setaffinity(0, core))
        time.sleep(0.5)
        return self

    def __exit__(self, *exc):
        self.p.kill()
        self.p.wait()


def rpd_part(lib, names, repeats):
    """One evaluation per (terrain, n, threads), interleaved within each repeat; then the same on
    `bumps` with a competing process on one core."""
    cases = []
    for n in (30_000, 100_000):
        engines = {}
        for name in names:
            V, F = height_field(name)
            X = bc.sample_by_density(V, F, np.ones(len(V)), n, np.random.default_rng(7))
            engines[name] = (rpd_bench.Engine(lib, V, F), X)
        times = {(name, t): [] for name in names for t in (1, 2)}
        for eng, X in engines.values():
            eng.evaluate(X, 1)  # warm-up
        la = load_average()
        for _ in range(repeats):
            for name, (eng, X) in engines.items():
                for t in (1, 2):
                    times[(name, t)].append(eng.evaluate(X, t)[0])
        for (name, t), ts in times.items():
            rec = dict(terrain=name, n=n, threads=t, contention=False, seconds=float(np.median(ts)), all=ts, load_average=la)
            if "flat" in names:
                flat = times[("flat", t)]
                rec["over_flat"] = float(np.median([a / b for a, b in zip(ts, flat)]))
            cases.append(rec)
            print(f"rpd {name:8s} n={n:<7} threads={t}  {rec['seconds'] * 1e3:8.1f} ms"
                  + (f"  x{rec['over_flat']:.2f} of flat" if "over_flat" in rec else ""), flush=True)
        if "bumps" in engines:
            eng, X = engines["bumps"]
            busy = {1: [], 2: []}
            with Competitor():
                la = load_average()
                for _ in range(repeats):
                    for t in (1, 2):
                        busy[t].append(eng.evaluate(X, t)[0])
            for t, ts in busy.items():
                cases.append(dict(terrain="bumps", n=n, threads=t, contention=True, seconds=float(np.median(ts)),
                                  all=ts, load_average=la))
                print(f"rpd bumps    n={n:<7} threads={t}  {cases[-1]['seconds'] * 1e3:8.1f} ms  (competing process)",
                      flush=True)
        del engines
    return cases


def sample_once(path, n, threads, tag, contention):
    out = os.path.join(bc.TMP, f"terrain_{tag}_{n}_{threads}.ply")
    stats = out + ".json"
    la = load_average()
    r = bc.check(bc.run_measured([bc.CLI, "sample", path, "-n", n, "--seed", 1, "--threads", threads,
                                  "-o", out, "--stats", stats]), f"sample {tag} n={n}")
    with open(stats) as f:
        st = json.load(f)
    os.remove(out)
    return dict(surface=tag, n=n, threads=threads, contention=contention, wall_seconds=r["wall"],
                library_seconds=st["time_seconds"]["total"], rpd_evaluations=st["rpd_evaluations"],
                peak_rss_mb=r["peak_rss_mb"], max_rel_capacity_error=st["max_rel_capacity_error"],
                empty_cells=st["empty_cells"], load_average=la)


def sampler_pair(path, n, tag, contention):
    """1 then 2 threads, back to back (with the competitor running through both if asked)."""
    def both():
        return [sample_once(path, n, t, tag, contention) for t in (1, 2)]
    if contention:
        with Competitor():
            recs = both()
    else:
        recs = both()
    for r in recs:
        print(f"sample {tag:9s} n={n:<8} threads={r['threads']} {'+competitor' if contention else 'alone      '} "
              f"{r['wall_seconds']:7.2f} s  {r['rpd_evaluations']:4d} RPD  {r['peak_rss_mb'] or 0:7.0f} MB  "
              f"worst {r['max_rel_capacity_error']:.1e}  empty {r['empty_cells']}  load {r['load_average']}",
              flush=True)
    return recs


def surface_file(name, g=GRID):
    V, F = height_field(name, g)
    tag = name if g == GRID else f"{name}_1m"
    return bc.Case(f"terrain_{tag}", "uniform", V, F).path, tag, len(F)


def sample_limit(triangles):
    """The most samples `capscatter sample` accepts on a mesh of `triangles` triangles, all of
    positive density (its refusal: max(65536, 16 per such triangle))."""
    return max(65536, 16 * triangles)


def sampler_part(names, counts, million):
    recs, triangles = [], {}
    surfaces = []
    for name in names:
        path, tag, nt = surface_file(name)
        surfaces.append((path, tag))
        triangles[tag] = nt
    for mesh in ("bunny00", "elk"):
        case = bc.Case(mesh, "uniform")
        surfaces.append((case.path, mesh))
        triangles[mesh] = len(case.F)
    for n in counts:
        for path, tag in surfaces:
            if n > sample_limit(triangles[tag]):
                print(f"sample {tag:9s} n={n:<8} skipped: the sampler refuses more than "
                      f"{sample_limit(triangles[tag])} samples on {triangles[tag]} triangles", flush=True)
                continue
            recs += sampler_pair(path, n, tag, False)
            if tag in ("bumps", "bunny00"):
                recs += sampler_pair(path, n, tag, True)
    if million:
        path, tag, nt = surface_file("bumps", GRID_1M)
        triangles[tag] = nt
        recs.append(sample_once(path, 1_000_000, 2, tag, False))
        r = recs[-1]
        print(f"sample {tag} n=1000000 threads=2  {r['wall_seconds']:.1f} s  {r['peak_rss_mb']:.0f} MB", flush=True)
    return recs, triangles


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--counts", default="10000,100000")
    ap.add_argument("--terrains", default=",".join(TERRAINS))
    ap.add_argument("--million", action="store_true", help="also 1M samples on the 1M-triangle terrain")
    ap.add_argument("--rpd-only", action="store_true")
    ap.add_argument("--sampler-only", action="store_true", help="keep the RPD part of --output")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--output", default=os.path.join(bc.RESULTS, "terrain.json"))
    args = ap.parse_args()
    names = [t for t in args.terrains.split(",") if t]
    unknown = [t for t in names if t not in TERRAINS]
    if unknown:
        raise bc.BenchError(f"unknown terrain(s) {unknown}; known: {', '.join(TERRAINS)}")
    bc.require_cli("sample")
    if args.rpd_only and args.sampler_only:
        raise bc.BenchError("--rpd-only and --sampler-only exclude each other")
    counts = [int(c) for c in args.counts.split(",")]
    if args.sampler_only:
        out = earlier_rpd_part(args.output)
        out["sampler_rerun"] = dict(date=time.strftime("%Y-%m-%d"), commit=bc.git_commit() or None,
                                    machine=bc.machine(), load_average_at_start=load_average())
        out["sampler"], out["triangles"] = sampler_part(names, counts, args.million)
        out["sampler_rerun"]["load_average_at_end"] = load_average()
        bc.save_json(args.output, out)
        return
    out = dict(machine=bc.machine(), cpu_count=os.cpu_count(), width_m=WIDTH, grid=GRID,
               load_average_at_start=load_average(), repeats=args.repeats,
               rpd=rpd_part(rpd_bench.load(), names, args.repeats))
    bc.save_json(args.output, out)  # the RPD part is kept if the sampler part fails
    if not args.rpd_only:
        out["sampler"], out["triangles"] = sampler_part(names, counts, args.million)
    out["load_average_at_end"] = load_average()
    bc.save_json(args.output, out)


def earlier_rpd_part(path):
    """The results at `path` without their sampler part (--sampler-only)."""
    try:
        with open(path) as f:
            out = json.load(f)
    except (OSError, ValueError) as e:
        raise bc.BenchError(f"--sampler-only needs an earlier run's {path}: {e}")
    if "rpd" not in out:
        raise bc.BenchError(f"{path} has no RPD part to keep")
    for key in ("sampler", "triangles", "sampler_rerun"):
        out.pop(key, None)
    return out



if __name__ == "__main__":
    try:
        main()
    except bc.BenchError as e:
        sys.exit(f"terrain_bench: error: {e}")
