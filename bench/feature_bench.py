#!/usr/bin/env python3
"""Feature-preserving sampling (paper section 5): `capscatter sample MESH -n N --feature-angle DEG`
on CGAL's fandisk (60 degrees, n = 5000) and on the generated CAD part of
tests/python/cad_model.py (a box with a chamfered cylinder boss; 40 degrees, so the chamfer's
45-degree edges count too; n = 5000).

Per run: time, RPD evaluations, the paper's relative capacity variance, worst cell, empty cells,
valence-6 share (`capscatter metrics --json`), delta_min / delta_avg, and the feature criteria of
tests/python/feature_criteria.py (its docstring defines them): the samples on the curves and their
largest distance to them (in bbox diagonals), the samples off the curves closer than 0.3 local
spacings to one (crowding) and the closest of them, the gaps between neighbours along each curve
in units of the local spacing (min, max, how many outside [0.6, 1.6], and whether each such gap
touches a corner's sample). The outputs stay in bench/results/tmp/ for bench/plot_features.py.

usage: /usr/bin/python3 bench/feature_bench.py [--n 5000] [--out JSON]
Wall-clock times on a shared machine are noisy: the 1-minute load average before and after each
run is recorded with it."""

import argparse
import json
import os
import sys

import numpy as np

import bench_common as bc
sys.path.insert(0, os.path.join(bc.REPO, "tests", "python"))
import feature_criteria as fc  # noqa: E402
from cad_model import cad_part  # noqa: E402
from cli_common import load_library, write_off  # noqa: E402

CASES = [("fandisk", 60.0), ("cad_part", 40.0)]


def mesh_path(name):
    if name != "cad_part":
        return bc.mesh_file(name)
    path = os.path.join(bc.TMP, "cad_part.off")
    os.makedirs(bc.TMP, exist_ok=True)
    write_off(path, *cad_part())
    return path


def run_case(name, angle, n, seed):
    mesh = mesh_path(name)
    V, F = bc.ref.read_off(mesh)
    out = os.path.join(bc.TMP, f"features_{name}_{n}.ply")
    stats = out + ".json"
    load_before = os.getloadavg()[0]
    res = bc.check(bc.run_measured([bc.CLI, "sample", mesh, "-n", n, "--feature-angle", angle, "--seed", seed,
                                    "-o", out, "--stats", stats]), f"sample {name}")
    load_after = os.getloadavg()[0]
    with open(stats) as fh:
        st = json.load(fh)
    p = bc.check(bc.run_measured([bc.CLI, "metrics", mesh, out, "--json"]), f"metrics {name}")
    m = json.loads(p["stdout"])
    s = bc.ref.read_ply_points(out)
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    h = np.full(len(X), np.sqrt(2 * bc.ref.mesh_area(V, F) / (np.sqrt(3) * len(X))))
    E = fc.feature_edges(load_library(), V, F, angle)
    crit = fc.measure(V, F, E, X, h)
    return dict(mesh=name, n=n, feature_angle=angle, seed=seed, vertices=len(V), triangles=len(F),
                feature_edges=len(E), corners=st["feature_corners"], feature_samples=st["feature_samples"],
                wall_seconds=res["wall"], library_seconds=st["time_seconds"]["total"],
                rpd_evaluations=st["rpd_evaluations"], capacity_variance=m["capacity_variance"],
                max_rel_capacity_error=m["max_rel_capacity_error"], empty_cells=m["empty_cells"],
                valence6_percent=m["valence_percent"].get("6", 0.0), delta_min=m["delta_min"],
                delta_avg=m["delta_avg"], criteria=crit, load_1min_before=load_before,
                load_1min_after=load_after)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=os.path.join(bc.RESULTS, "features.json"))
    a = ap.parse_args()
    bc.require_cli("sample")
    records = []
    for name, angle in CASES:
        r = run_case(name, angle, a.n, a.seed)
        print(json.dumps(r), flush=True)
        records.append(r)
    bc.save_json(a.out, dict(machine=bc.machine(), command=" ".join(sys.argv), records=records))


if __name__ == "__main__":
    main()
