#!/usr/bin/env python3
"""Feature-preserving sampling over many meshes, sizes and seeds: does the run converge?

`capscatter sample MESH -n N --feature-angle 60 --seed S` on CGAL's meshes with sharp edges
(data.tar.gz of libcgal-demo; most of them never used to tune the sampler), N in 1000 and 3000,
seeds 0-3. Per run: converged or the error (NOT_CONVERGED, or refused with more corners than
samples), time, RPD evaluations, repair steps, corners holding a sample, worst cell, and the
spacing: delta_min and the pairs closer than half a spacing, in units of the uniform hexagonal
spacing sqrt(2 A / (sqrt(3) n)).
A failing run is a clear error with no result; the sweep counts how often that happens.
--meshes picks other CGAL meshes (a hold-out set: meshes not used to tune the sampler while it
was changed); --density lfs adds the adaptive density (its runs leave out the spacing figures, which
assume a uniform density), and --angle 0 turns the features off.

usage: /usr/bin/python3 bench/feature_sweep.py [--sizes 1000 3000] [--seeds 4] [--meshes A,B,...]
                                             [--density lfs] [--angle DEG] [--out JSON]"""

import argparse
import json
import os
import sys

import numpy as np

import bench_common as bc

MESHES = ["couplingdown", "pinion", "anchor_dense", "cheese", "b9_mesh", "blade", "cube-meshed",
          "rotor", "rotor_small", "part", "mech-holes-shark", "fandisk_large", "turbine",
          "cylinder_locally_refined", "ALSTOM_TEST4", "fandisk", "joint", "anchor"]


def spacing_figures(mesh, samples):
    """delta_min and the count of pairs closer than half a spacing (uniform spacing units)."""
    V, F = bc.ref.read_off(bc.mesh_file(mesh))
    s = bc.ref.read_ply_points(samples)
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    h = np.sqrt(2 * bc.ref.mesh_area(V, F) / (np.sqrt(3) * len(X)))
    D = np.linalg.norm(X[:, None, :] - X[None], axis=2)
    D[np.diag_indices(len(X))] = np.inf
    return dict(delta_min=round(float(D.min() / h), 4), pairs_under_half=int((D < 0.5 * h).sum() // 2))


def run_one(mesh, n, seed, angle=60, density=None):
    out = os.path.join(bc.TMP, "sweep.ply")
    stats = out + ".json"
    for p in (out, stats):
        if os.path.exists(p):
            os.remove(p)
    cmd = [bc.CLI, "sample", bc.mesh_file(mesh), "-n", n, "--seed", seed, "-o", out, "--stats", stats]
    cmd += ["--feature-angle", angle] if angle > 0 else []
    cmd += ["--density", density] if density else []
    res = bc.run_measured(cmd)
    row = dict(mesh=mesh, n=n, seed=seed, wall_s=round(res["wall"], 2), ok=res["returncode"] == 0)
    if row["ok"]:
        with open(stats) as fh:
            st = json.load(fh)
        row.update(rpd_evaluations=st["rpd_evaluations"], repairs=st.get("feature_repairs", 0),
                   corners=st.get("feature_corners", 0), max_rel_error=st["max_rel_capacity_error"],
                   empty_cells=st["empty_cells"], **({} if density else spacing_figures(mesh, out)))
    else:
        row["error"] = res["stderr"].strip().splitlines()[-1] if res["stderr"].strip() else "exit %d" % res["returncode"]
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 3000])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--meshes", default=",".join(MESHES), help="CGAL mesh names, comma-separated")
    ap.add_argument("--density", default=None, help="the CLI's --density (e.g. lfs; default uniform)")
    ap.add_argument("--angle", type=float, default=60, help="--feature-angle (0: no feature curves)")
    ap.add_argument("--out", default=os.path.join(bc.RESULTS, "feature_sweep.json"))
    args = ap.parse_args()
    bc.require_cli("sample")
    rows = []
    for mesh in args.meshes.split(","):
        for n in args.sizes:
            for seed in range(args.seeds):
                row = run_one(mesh, n, seed, args.angle, args.density)
                rows.append(row)
                print(json.dumps(row), flush=True)
    failed = [r for r in rows if not r["ok"]]
    summary = dict(runs=len(rows), failed=len(failed),
                   failed_runs=["%s %d seed %d" % (r["mesh"], r["n"], r["seed"]) for r in failed],
                   repaired=sum(1 for r in rows if r["ok"] and r["repairs"] > 0))
    options = dict(angle=args.angle, density=args.density or "uniform", sizes=args.sizes, seeds=args.seeds)
    bc.save_json(args.out, dict(machine=bc.machine(), options=options, summary=summary, runs=rows))
    print(json.dumps(summary), file=sys.stderr)


if __name__ == "__main__":
    main()
