#!/usr/bin/env python3
"""Adaptive sampling by the local feature size (the paper's rho = 1 / lfs^2 experiments):
`capscatter sample MESH -n N --density lfs` on CGAL's bunny00, elk, armadillo and fandisk.

Per mesh: the time of capscatter_density_lfs alone (ctypes) and of the whole CLI run (lfs
included), the paper's relative capacity variance and the valence-6 share (`capscatter metrics
--density lfs`), the worst cell's relative capacity error, empty cells, and delta_min / delta_avg
in units of the LOCAL spacing: for a sample i of target mass t_i where the density is rho_i, its
cell covers about a_i = t_i / rho_i, and a hexagonal packing of such cells has spacing
h_i = sqrt(2 a_i / sqrt(3)); the distance d_ij of i to its nearest neighbour j is divided by
(h_i + h_j) / 2.

usage: /usr/bin/python3 bench/adaptive_bench.py [--n 5000] [--meshes bunny00,elk,...] [--out JSON]
Wall-clock times on a shared machine are noisy: the 1-minute load average before and after each
run is recorded with it."""

import argparse
import ctypes as C
import json
import os
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

import bench_common as bc

MESHES = ["bunny00", "elk", "armadillo", "fandisk"]


def library_density(V, F, strength):
    """(lfs, rho, seconds) from capscatter_density_lfs."""
    L = C.CDLL(bc.LIB)
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    L.capscatter_mesh_create.argtypes = [dp, C.c_int32, ip, C.c_int32, dp, C.POINTER(C.c_void_p)]
    L.capscatter_mesh_free.argtypes = [C.c_void_p]
    L.capscatter_density_lfs.argtypes = [C.c_void_p, C.c_double, dp, dp]
    L.capscatter_last_error.restype = C.c_char_p
    V = np.ascontiguousarray(V, np.float64)
    F = np.ascontiguousarray(F, np.int32)
    m = C.c_void_p()
    if L.capscatter_mesh_create(V.ctypes.data_as(dp), len(V), F.ctypes.data_as(ip), len(F), None, C.byref(m)):
        raise bc.BenchError(L.capscatter_last_error().decode())
    lfs, rho = np.empty(len(V)), np.empty(len(V))
    t0 = time.perf_counter()
    st = L.capscatter_density_lfs(m, strength, lfs.ctypes.data_as(dp), rho.ctypes.data_as(dp))
    dt = time.perf_counter() - t0
    L.capscatter_mesh_free(m)
    if st:
        raise bc.BenchError(L.capscatter_last_error().decode())
    return lfs, rho, dt


def local_deltas(s, F, rho):
    """(delta_min, delta_avg) in units of the local hexagonal spacing (module docstring)."""
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    f, u, v = s["face"].astype(int), s["u"], s["v"]
    r = rho[F[f]]
    rho_i = (1 - u - v) * r[:, 0] + u * r[:, 1] + v * r[:, 2]
    h = np.sqrt(2 * (s["capacity"] / rho_i) / np.sqrt(3))
    d, j = cKDTree(X).query(X, k=2)
    ratio = d[:, 1] / (0.5 * (h + h[j[:, 1]]))
    return float(ratio.min()), float(ratio.mean())


def run_mesh(name, n, strength, seed):
    mesh = bc.mesh_file(name)
    V, F = bc.ref.read_off(mesh)
    lfs, rho, lfs_seconds = library_density(V, F, strength)
    out = os.path.join(bc.TMP, f"adaptive_{name}_{n}.ply")
    stats = out + ".json"
    load_before = os.getloadavg()[0]
    res = bc.check(bc.run_measured([bc.CLI, "sample", mesh, "-n", n, "--density", "lfs", "--lfs-strength",
                                    strength, "--seed", seed, "-o", out, "--stats", stats]), f"sample {name}")
    load_after = os.getloadavg()[0]
    with open(stats) as fh:
        st = json.load(fh)
    p = bc.check(bc.run_measured([bc.CLI, "metrics", mesh, out, "--density", "lfs", "--lfs-strength", strength,
                                  "--json"]), f"metrics {name}")
    m = json.loads(p["stdout"])
    dmin, davg = local_deltas(bc.ref.read_ply_points(out), F, rho)
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    return dict(mesh=name, n=n, strength=strength, seed=seed, vertices=len(V), triangles=len(F),
                lfs_seconds=lfs_seconds, wall_seconds=res["wall"], peak_rss_mb=res["peak_rss_mb"],
                library_seconds=st["time_seconds"]["total"], rpd_evaluations=st["rpd_evaluations"],
                lfs_over_diagonal=[float(q) for q in np.percentile(lfs / diag, [0, 50, 100])],
                density_range=float(rho.max() / rho.min()),
                capacity_variance=m["capacity_variance"], max_rel_capacity_error=m["max_rel_capacity_error"],
                empty_cells=m["empty_cells"], valence6_percent=m["valence_percent"].get("6", 0.0),
                delta_min_local=dmin, delta_avg_local=davg,
                load_1min_before=load_before, load_1min_after=load_after)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--strength", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--meshes", default=",".join(MESHES))
    ap.add_argument("--out", default=os.path.join(bc.RESULTS, "adaptive.json"))
    a = ap.parse_args()
    bc.require_cli("sample")
    records = []
    for name in a.meshes.split(","):
        r = run_mesh(name, a.n, a.strength, a.seed)
        print(json.dumps(r), flush=True)
        records.append(r)
    bc.save_json(a.out, dict(machine=bc.machine(), command=" ".join(sys.argv), records=records))


if __name__ == "__main__":
    main()
