"""peer_random.py -- the baseline peer: n i.i.d. points with probability proportional to the
density (a triangle by its mass, then a point inside by rejection against the linear density).

usage: peer_random.py MESH.npz N SEED OUT.xyz OUT.json   (MESH.npz: V, F, rho)"""
import json
import sys
import time

import numpy as np

import bench_common as bc


def main(mesh, n, seed, out_xyz, out_json):
    d = np.load(mesh)
    t0 = time.perf_counter()
    P = bc.sample_by_density(d["V"], d["F"], d["rho"], int(n), np.random.default_rng(int(seed)))
    dt = time.perf_counter() - t0
    np.savetxt(out_xyz, P, fmt="%.17g")
    with open(out_json, "w") as f:
        json.dump(dict(time=dt, count=len(P)), f)


if __name__ == "__main__":
    main(*sys.argv[1:6])
