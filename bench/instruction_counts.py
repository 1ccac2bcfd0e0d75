"""instruction_counts.py -- instructions of a whole sampler run with each RPD neighbour source,
counted by valgrind's callgrind (repeatable on a shared machine, where wall time is not).

usage: instruction_counts.py [--n 10000] [--output results/instructions.json]

For bumps (terrain_bench.py's 257 x 257 height field, 131K triangles) and bunny00:
`capscatter sample MESH -n N --seed 1 --threads 1` under `valgrind --tool=callgrind`, once with
CAPSCATTER_NEIGHBOURS=triangulation and once with =candidates (the two sources of a surface run
side by side, one per core); the instructions of the whole process (the "I refs" total), its RPD
evaluations and worst cell, and whether the two sources wrote the same bytes. Needs Debian's
`valgrind`; about 5 minutes per surface on 2 cores."""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys

import bench_common as bc
import terrain_bench as tb

SOURCES = ("triangulation", "candidates")


def surface_path(name):
    return tb.surface_file(name)[0] if name in tb.TERRAINS else bc.Case(name, "uniform").path


def start(path, n, source, name):
    """A callgrind run of the sampler in the background; returns (process, output path, log)."""
    out = os.path.join(bc.TMP, f"instructions_{name}_{source}.ply")
    log = open(out + ".log", "w+")
    env = dict(os.environ, CAPSCATTER_NEIGHBOURS=source)
    p = subprocess.Popen(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}.callgrind",
                          bc.CLI, "sample", path, "-n", str(n), "--seed", "1", "--threads", "1",
                          "-o", out, "--stats", out + ".json"], stdout=subprocess.DEVNULL, stderr=log, env=env)
    return p, out, log


def finish(p, out, log, what):
    if p.wait() != 0:
        log.seek(0)
        raise bc.BenchError(f"{what} failed: {log.read()[-2000:]}")
    log.seek(0)
    m = re.search(r"I\s+refs:\s+([\d,]+)", log.read())
    log.close()
    if not m:
        raise bc.BenchError(f"{what}: no instruction total in valgrind's output")
    with open(out + ".json") as f:
        st = json.load(f)
    os.remove(out + ".callgrind")
    return dict(instructions=int(m.group(1).replace(",", "")), rpd_evaluations=st["rpd_evaluations"],
                max_rel_capacity_error=st["max_rel_capacity_error"], empty_cells=st["empty_cells"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--output", default=os.path.join(bc.RESULTS, "instructions.json"))
    a = ap.parse_args()
    if not shutil.which("valgrind"):
        raise bc.BenchError("valgrind missing (Debian package 'valgrind')")
    bc.require_cli("sample")
    os.makedirs(bc.TMP, exist_ok=True)
    cases = []
    for name in ("bumps", "bunny00"):
        path = surface_path(name)
        runs = {s: start(path, a.n, s, name) for s in SOURCES}
        rec = dict(surface=name, n=a.n)
        for s, (p, out, log) in runs.items():
            rec[s] = finish(p, out, log, f"{name} ({s})")
        with open(runs["triangulation"][1], "rb") as f1, open(runs["candidates"][1], "rb") as f2:
            rec["same_bytes"] = f1.read() == f2.read()
        cases.append(rec)
        print(f"{name:8s} n={a.n}  triangulation {rec['triangulation']['instructions'] / 1e9:6.2f} G  "
              f"candidates {rec['candidates']['instructions'] / 1e9:6.2f} G  "
              f"evaluations {rec['triangulation']['rpd_evaluations']} / {rec['candidates']['rpd_evaluations']}",
              flush=True)
    bc.save_json(a.output, dict(machine=bc.machine(), tool="valgrind --tool=callgrind", cases=cases))
    print("wrote", a.output)


if __name__ == "__main__":
    try:
        main()
    except bc.BenchError as e:
        sys.exit(f"instruction_counts: error: {e}")
