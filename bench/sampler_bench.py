#!/usr/bin/env python3
"""Sampler benchmark (issue 3, acceptance 2-4): full `capscatter sample` pipeline timings on
bunny00 (10K, 100K samples) and elk (1K), warm start after a 5% density edit on 10% of the
surface, and blue-noise quality (delta_min, valence-6 share) of random sampling, plain Lloyd,
ours without and with the randomness improvement.

Standalone: /usr/bin/python3 bench/sampler_bench.py [--build BUILD] [--quick] [--out JSON]
CGAL's sample meshes come from /usr/share/doc/libcgal-dev/data.tar.gz (extracted to a temp dir).
Times are wall-clock of the CLI process (mesh loading included) and the library's own total
from --stats; the machine is shared, so each timing is the best of --repeat runs."""

import argparse
import ctypes as C
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "tests", "python"))
import rpd_reference as ref  # noqa: E402

CGAL_DATA = "/usr/share/doc/libcgal-dev/data.tar.gz"


def extract(name, d):
    p = os.path.join(d, "data", "meshes", name)
    if not os.path.exists(p):
        with tarfile.open(CGAL_DATA) as t:
            t.extract(f"data/meshes/{name}", d)
    return p


class Runner:
    def __init__(self, build):
        self.cli = os.path.join(build, "bin", "capscatter")
        self.lib_path = os.path.join(build, "lib", "libcapscatter.so")

    def run(self, *args):
        t0 = time.perf_counter()
        r = subprocess.run([self.cli, *map(str, args)], capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if r.returncode != 0:
            raise RuntimeError(f"capscatter {' '.join(map(str, args))}: {r.stderr.strip()}")
        return dt, r.stdout

    def sample(self, mesh, n, out, *extra, repeat=1):
        best = None
        for _ in range(repeat):
            stats = out + ".json"
            wall, _ = self.run("sample", mesh, "-n", n, "-o", out, "--stats", stats, *extra)
            st = json.load(open(stats))
            if best is None or wall < best[0]:
                best = (wall, st)
        return best

    def metrics(self, mesh, pts, *extra):
        _, out = self.run("metrics", mesh, pts, "--json", *extra)
        return json.loads(out)


def xyz_of(ply):
    s = ref.read_ply_points(ply)
    return np.stack([s["x"], s["y"], s["z"]], 1)


def write_xyz(path, X):
    np.savetxt(path, X, fmt="%.17g")


def random_surface_points(V, F, n, rng):
    T = V[F]
    a = 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
    f = rng.choice(len(F), n, p=a / a.sum())
    s, r = np.sqrt(rng.random(n)), rng.random(n)
    return (1 - s)[:, None] * T[f, 0] + (s * (1 - r))[:, None] * T[f, 1] + (s * r)[:, None] * T[f, 2]


class SamplerOptions(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("threads", C.c_int32), ("seed", C.c_uint64),
                ("tolerance", C.c_double), ("max_rounds", C.c_int32), ("max_newton_iterations", C.c_int32),
                ("lloyd_init_steps", C.c_int32), ("randomness", C.c_int32), ("warm_start_weights", C.c_int32),
                ("progress", C.c_void_p), ("progress_user_data", C.c_void_p)]


def plain_lloyd(runner, V, F, n, steps):
    """Positions after `steps` plain Lloyd iterations (weights 0) from the same random start as
    the sampler: the sampler with max_rounds 0, no randomness, lloyd_init_steps = steps (its
    final weight solve changes weights only, the positions are Lloyd's)."""
    L = C.CDLL(runner.lib_path)
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    L.capscatter_mesh_create.argtypes = [dp, C.c_int32, ip, C.c_int32, dp, C.POINTER(C.c_void_p)]
    L.capscatter_sample.argtypes = [C.c_void_p, C.c_int32, ip, dp, dp, dp, ip, C.POINTER(SamplerOptions),
                                    C.POINTER(C.c_void_p)]
    L.capscatter_result_samples.argtypes = [C.c_void_p, dp, dp, dp, dp, dp, ip, ip, dp]
    L.capscatter_result_free.argtypes = [C.c_void_p]
    L.capscatter_mesh_free.argtypes = [C.c_void_p]
    L.capscatter_last_error.restype = C.c_char_p
    Vc = np.ascontiguousarray(V, float)
    Fc = np.ascontiguousarray(F, np.int32)
    mesh = C.c_void_p()
    assert L.capscatter_mesh_create(Vc.ctypes.data_as(dp), len(Vc), Fc.ctypes.data_as(ip), len(Fc), None,
                                    C.byref(mesh)) == 0
    opt = SamplerOptions()
    L.capscatter_sampler_options_defaults(C.byref(opt))
    opt.max_rounds, opt.randomness, opt.lloyd_init_steps = 0, 0, steps
    res = C.c_void_p()
    counts = (C.c_int32 * 1)(n)
    st = L.capscatter_sample(mesh, 1, counts, None, None, None, None, C.byref(opt), C.byref(res))
    if st != 0:
        raise RuntimeError(L.capscatter_last_error().decode())
    X = np.zeros((n, 3))
    L.capscatter_result_samples(res, X.ctypes.data_as(dp), None, None, None, None, None, None, None)
    L.capscatter_result_free(res)
    L.capscatter_mesh_free(mesh)
    return X


def quality(runner, mesh, pts):
    m = runner.metrics(mesh, pts)
    return {"delta_min": m["delta_min"], "delta_avg": m["delta_avg"],
            "valence6_share": m["valence_percent"].get("6", 0.0) / 100.0,
            "max_rel_capacity_error": m["max_rel_capacity_error"], "empty_cells": m["empty_cells"]}


def timing_case(runner, mesh, n, tmp, repeat):
    out = os.path.join(tmp, f"t_{os.path.basename(mesh)}_{n}.ply")
    wall, st = runner.sample(mesh, n, out, repeat=repeat)
    return {"mesh": os.path.basename(mesh), "n": n, "wall_seconds": wall, "library_seconds": st["time_seconds"]["total"],
            "phases": st["time_seconds"], "rpd_evaluations": st["rpd_evaluations"], "rounds": st["rounds"],
            "max_rel_capacity_error": st["max_rel_capacity_error"], "empty_cells": st["empty_cells"],
            "valence6_share": st["valence6_share"]}


def warm_start_case(runner, V, F, n, tmp, repeat):
    """Density 1 -> 1.05 on about 10% of the area (the faces highest along the bbox diagonal);
    warm-started re-run versus a cold run on the edited mesh."""
    cols = [("x", "double", V[:, 0]), ("y", "double", V[:, 1]), ("z", "double", V[:, 2])]
    T = V[F]
    area = 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
    axis = (V.max(0) - V.min(0))
    h = V @ (axis / np.linalg.norm(axis))
    # threshold on the height so that faces with all vertices above it hold ~10% of the area
    hs = np.sort(h)[::-1]
    lo, hi = 0, len(hs) - 1
    fh = h[F].min(axis=1)
    while lo < hi:
        mid = (lo + hi) // 2
        if area[fh >= hs[mid]].sum() < 0.1 * area.sum():
            lo = mid + 1
        else:
            hi = mid
    thr = hs[lo]
    rho2 = np.where(h >= thr, 1.05, 1.0)
    base, edit = os.path.join(tmp, "base.ply"), os.path.join(tmp, "edit.ply")
    ref.write_ply_points(base, cols + [("density", "double", np.ones(len(V)))], faces=F)
    ref.write_ply_points(edit, cols + [("density", "double", rho2)], faces=F)
    a, b, c = (os.path.join(tmp, x) for x in ("warm_a.ply", "warm_b.ply", "warm_c.ply"))
    cold_base = runner.sample(base, n, a, "--density", "density", repeat=1)
    cold_edit = runner.sample(edit, n, c, "--density", "density", repeat=repeat)
    warm = runner.sample(edit, n, b, "--density", "density", "--init", a, repeat=repeat)
    Xa, Xb = xyz_of(a), xyz_of(b)
    edited_faces_area = area[rho2[F].max(axis=1) > 1.0].sum() / area.sum()
    # Samples outside the edited region: their containing triangle has no edited vertex.
    sa = ref.read_ply_points(a)
    outside = rho2[F[sa["face"].astype(int)]].max(axis=1) == 1.0
    spacing = np.sqrt(2 * area.sum() / (np.sqrt(3) * n))
    d = np.linalg.norm(Xa - Xb, axis=1)
    q = runner.metrics(edit, b, "--density", "density")
    return {"n": n, "edited_area_fraction": float(edited_faces_area),
            "cold_seconds_edited_mesh": cold_edit[1]["time_seconds"]["total"],
            "cold_seconds_original_mesh": cold_base[1]["time_seconds"]["total"],
            "warm_seconds": warm[1]["time_seconds"]["total"],
            "time_ratio": warm[1]["time_seconds"]["total"] / cold_edit[1]["time_seconds"]["total"],
            "warm_rpd_evaluations": warm[1]["rpd_evaluations"],
            "warm_relaxed_samples": warm[1]["warm_relaxed_samples"],
            "median_displacement_outside_over_spacing": float(np.median(d[outside]) / spacing),
            "mean_displacement_outside_over_spacing": float(np.mean(d[outside]) / spacing),
            "max_rel_capacity_error": q["max_rel_capacity_error"], "empty_cells": q["empty_cells"],
            "warm_stats": warm[1], "cold_stats_edited_mesh": cold_edit[1]}


def blue_noise_case(runner, mesh, V, F, n, tmp):
    rng = np.random.default_rng(1)
    out = {}
    p = os.path.join(tmp, "random.xyz")
    write_xyz(p, random_surface_points(V, F, n, rng))
    out["random"] = quality(runner, mesh, p)
    p = os.path.join(tmp, "lloyd.xyz")
    write_xyz(p, plain_lloyd(runner, V, F, n, 30))
    out["plain_lloyd_30"] = quality(runner, mesh, p)
    for label, extra in (("ours_no_randomness", ("--no-randomness",)), ("ours", ()),
                         ("ours_paper_weight_reset", ("--reset-weights",))):
        p = os.path.join(tmp, f"{label}.ply")
        wall, st = runner.sample(mesh, n, p, *extra)
        out[label] = quality(runner, mesh, p)
        out[label].update({"library_seconds": st["time_seconds"]["total"], "rpd_evaluations": st["rpd_evaluations"],
                           "rounds": st["rounds"]})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.environ.get("CAPSCATTER_BUILD", os.path.join(REPO, "build")))
    ap.add_argument("--out", default=os.path.join(HERE, "results", "sampler.json"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="skip the 100K run")
    ap.add_argument("--only", choices=["timings", "warm", "quality"], action="append",
                    help="run only these parts (repeatable; default: all)")
    args = ap.parse_args()
    runner = Runner(args.build)
    res = {"machine": {"cpus": os.cpu_count(), "load_average_at_start": os.getloadavg()}}
    with tempfile.TemporaryDirectory() as tmp:
        bunny = extract("bunny00.off", tmp)
        elk = extract("elk.off", tmp)
        Vb, Fb = ref.read_off(bunny)
        Fb = np.asarray(Fb)
        cases = [(elk, 1000), (bunny, 10000)] + ([] if args.quick else [(bunny, 100000)])
        parts = set(args.only or ["timings", "warm", "quality"])
        res["timings"] = []
        for mesh, n in (cases if "timings" in parts else []):
            r = timing_case(runner, mesh, n, tmp, args.repeat if n <= 10000 else 1)
            print(json.dumps(r), flush=True)
            res["timings"].append(r)
        res["targets_seconds"] = {"elk.off/1000": 0.2, "bunny00.off/10000": 2.0, "bunny00.off/100000": 30.0}
        if "warm" in parts:
            res["warm_start"] = warm_start_case(runner, Vb, Fb, 10000, tmp, args.repeat)
            print(json.dumps(res["warm_start"]), flush=True)
        if "quality" in parts:
            res["blue_noise_bunny_10k"] = blue_noise_case(runner, bunny, Vb, Fb, 10000, tmp)
            print(json.dumps(res["blue_noise_bunny_10k"]), flush=True)
    res["machine"]["load_average_at_end"] = os.getloadavg()
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(res, f, indent=2)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
