"""peer_lloyd.py -- Lloyd's algorithm for a centroidal Voronoi tessellation on the surface (the
CVT peer, power weights 0): start from random points by density, then repeatedly move every
site to the density-weighted barycenter of its restricted Voronoi cell (`capscatter cells`, the
exact engine) and project it back onto the surface (closest_point.project_walk).

usage: peer_lloyd.py MESH_FOR_CLI MESH.npz N SEED ITERATIONS OUT.xyz OUT.json [--density PROP]
Time covers the whole loop, including the CLI processes and their file I/O."""
import json
import os
import subprocess
import sys
import time

import numpy as np

import bench_common as bc
from closest_point import FaceRings, project_walk


def main(argv):
    density_args = []
    if "--density" in argv:
        i = argv.index("--density")
        density_args = argv[i:i + 2]
        argv = argv[:i] + argv[i + 2:]
    mesh_cli, npz, n, seed, iters, out_xyz, out_json = argv[:7]
    n, seed, iters = int(n), int(seed), int(iters)
    d = np.load(npz)
    V, F, rho = d["V"], d["F"], d["rho"]
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    P, faces = bc.sample_by_density(V, F, rho, n, rng, return_faces=True)
    rings = FaceRings(F)
    work = os.path.join(bc.TMP, f"lloyd_{os.getpid()}")
    os.makedirs(work, exist_ok=True)
    sites, cells = os.path.join(work, "sites.ply"), os.path.join(work, "cells.ply")
    moves = []
    for it in range(iters):
        bc.ref.write_ply_points(sites, [("x", "double", P[:, 0]), ("y", "double", P[:, 1]),
                                        ("z", "double", P[:, 2])])
        r = subprocess.run([bc.CLI, "cells", mesh_cli, sites, "-o", cells, *density_args],
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"capscatter cells failed: {r.stderr.strip()}")
        c = bc.ref.read_ply_points(cells)
        B = np.stack([c["cx"], c["cy"], c["cz"]], axis=1)
        Q, faces = project_walk(V, F, rings, B, faces)
        moves.append(float(np.linalg.norm(Q - P, axis=1).mean()))
        P = Q
    dt = time.perf_counter() - t0
    np.savetxt(out_xyz, P, fmt="%.17g")
    with open(out_json, "w") as f:
        json.dump(dict(time=dt, count=len(P), iterations=iters, mean_move=moves), f)


if __name__ == "__main__":
    main(sys.argv[1:])
