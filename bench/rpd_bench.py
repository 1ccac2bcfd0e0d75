"""rpd_bench.py -- time of one full restricted power diagram evaluation by the engine, through
ctypes on build/lib/libcapscatter.so, timing only the C call.

usage: rpd_bench.py [--full] [--repeats R]
  headline: bunny00 (75K triangles) with 10K and 100K random sites on the surface (uniform by
            area), weights 0, all cores and 1 thread;
  scaling:  sites 1K..100K on bunny00, and triangles 75K / 300K (/ 1.2M with --full) by 1-to-4
            midpoint subdivision of bunny00 with 10K sites.
Two calls are timed: capscatter_rpd_evaluate (masses, centroids, valences) and
capscatter_rpd_hessian (regular triangulation + clipping + masses + moments + Hessian couplings:
the full evaluation the Newton solver needs; pair arrays are preallocated so one call does it).
Median of R repeats after one warm-up. Writes bench/results/rpd.json and rpd_scaling.png."""

import argparse
import ctypes as C
import os
import sys
import time

import numpy as np

import bench_common as bc


class RpdOptions(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("threads", C.c_int32)]


def load():
    if not os.path.exists(bc.LIB):
        raise bc.BenchError(f"{bc.LIB} not built")
    lib = C.CDLL(bc.LIB)
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    lib.capscatter_mesh_create.argtypes = [dp, C.c_int32, ip, C.c_int32, dp, C.POINTER(C.c_void_p)]
    lib.capscatter_mesh_free.argtypes = [C.c_void_p]
    lib.capscatter_rpd_evaluate.argtypes = [C.c_void_p, dp, dp, C.c_int32, C.POINTER(RpdOptions), dp, dp, ip, dp]
    lib.capscatter_rpd_hessian.argtypes = [C.c_void_p, dp, dp, C.c_int32, C.POINTER(RpdOptions),
                                           C.POINTER(C.c_int64), ip, dp]
    lib.capscatter_last_error.restype = C.c_char_p
    return lib


def ptr(a, t=C.c_double):
    return a.ctypes.data_as(C.POINTER(t))


class Engine:
    def __init__(self, lib, V, F):
        self.lib = lib
        self.V = np.ascontiguousarray(V, dtype=np.float64)
        self.F = np.ascontiguousarray(F, dtype=np.int32)
        self.mesh = C.c_void_p()
        self._ok(lib.capscatter_mesh_create(ptr(self.V), len(self.V), ptr(self.F, C.c_int32), len(self.F), None,
                                            C.byref(self.mesh)))

    def _ok(self, status):
        if status != 0:
            raise bc.BenchError(f"libcapscatter error {status}: {self.lib.capscatter_last_error().decode()}")

    def evaluate(self, X, threads):
        n = len(X)
        X = np.ascontiguousarray(X, dtype=np.float64)
        m, c, v = np.empty(n), np.empty(3 * n), np.empty(n, dtype=np.int32)
        o = RpdOptions(C.sizeof(RpdOptions), threads)
        t0 = time.perf_counter()
        self._ok(self.lib.capscatter_rpd_evaluate(self.mesh, ptr(X), None, n, C.byref(o), ptr(m), ptr(c),
                                                  ptr(v, C.c_int32), None))
        return time.perf_counter() - t0, m, v

    def hessian(self, X, threads, capacity):
        n = len(X)
        X = np.ascontiguousarray(X, dtype=np.float64)
        o = RpdOptions(C.sizeof(RpdOptions), threads)
        pairs, vals = np.empty(2 * capacity, dtype=np.int32), np.empty(capacity)
        k = C.c_int64(capacity)
        t0 = time.perf_counter()
        self._ok(self.lib.capscatter_rpd_hessian(self.mesh, ptr(X), None, n, C.byref(o), C.byref(k),
                                                 ptr(pairs, C.c_int32), ptr(vals)))
        return time.perf_counter() - t0, int(k.value)

    def pair_count(self, X):
        X = np.ascontiguousarray(X, dtype=np.float64)
        k = C.c_int64(0)
        self._ok(self.lib.capscatter_rpd_hessian(self.mesh, ptr(X), None, len(X), None, C.byref(k), None, None))
        return int(k.value)

    def __del__(self):
        if getattr(self, "mesh", None):
            self.lib.capscatter_mesh_free(self.mesh)


def subdivide(V, F):
    """1-to-4 midpoint subdivision (same surface, 4x the triangles)."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(e, axis=0, return_inverse=True)
    inv = inv.ravel()
    mid = len(V) + inv.reshape(3, -1).T  # [nf, 3]: midpoints of edges 01, 12, 20
    V2 = np.vstack([V, 0.5 * (V[uniq[:, 0]] + V[uniq[:, 1]])])
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    m01, m12, m20 = mid[:, 0], mid[:, 1], mid[:, 2]
    F2 = np.concatenate([np.c_[a, m01, m20], np.c_[m01, b, m12], np.c_[m20, m12, c], np.c_[m01, m12, m20]])
    return V2, F2


def time_case(eng, X, threads, repeats):
    cap = max(16 * len(X), eng.pair_count(X))
    eng.evaluate(X, threads)  # warm-up
    ev = [eng.evaluate(X, threads)[0] for _ in range(repeats)]
    he = [eng.hessian(X, threads, cap)[0] for _ in range(repeats)]
    return dict(evaluate=float(np.median(ev)), full=float(np.median(he)), evaluate_all=ev, full_all=he)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    lib = load()
    V, F = bc.ref.read_off(bc.mesh_file("bunny00"))
    rng = np.random.default_rng(42)
    eng = Engine(lib, V, F)
    out = dict(machine=bc.machine(), mesh="bunny00", triangles=int(len(F)), headline=[], scaling_sites=[],
               scaling_triangles=[], repeats=args.repeats)
    ones = np.ones(len(V))
    for n in (10_000, 100_000):
        X = bc.sample_by_density(V, F, ones, n, rng)
        for threads in (0, 1):
            r = time_case(eng, X, threads, args.repeats)
            r.update(n=n, threads=threads if threads else os.cpu_count(), load_average=os.getloadavg()[0])
            out["headline"].append(r)
            print(f"rpd bunny00 n={n:<7} threads={r['threads']}  evaluate {r['evaluate'] * 1e3:8.1f} ms  "
                  f"full (with Hessian) {r['full'] * 1e3:8.1f} ms", flush=True)
    for n in (1_000, 3_000, 10_000, 30_000, 100_000):
        X = bc.sample_by_density(V, F, ones, n, rng)
        r = time_case(eng, X, 0, args.repeats)
        r.update(n=n, triangles=int(len(F)))
        out["scaling_sites"].append(r)
        print(f"rpd scaling sites n={n:<7} tri={len(F)}  full {r['full'] * 1e3:8.1f} ms", flush=True)
    Vs, Fs = V, F
    levels = 3 if args.full else 2
    for level in range(levels):
        if level:
            Vs, Fs = subdivide(Vs, Fs)
        e = Engine(lib, Vs, Fs)
        X = bc.sample_by_density(Vs, Fs, np.ones(len(Vs)), 10_000, rng)
        r = time_case(e, X, 0, args.repeats)
        r.update(n=10_000, triangles=int(len(Fs)))
        out["scaling_triangles"].append(r)
        print(f"rpd scaling triangles tri={len(Fs):<8} n=10000  full {r['full'] * 1e3:8.1f} ms", flush=True)
        del e
    bc.save_json(os.path.join(bc.RESULTS, "rpd.json"), out)
    plot(out)


def plot(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    s = out["scaling_sites"]
    axs[0].loglog([r["n"] for r in s], [r["full"] for r in s], "o-", label="full (with Hessian)")
    axs[0].loglog([r["n"] for r in s], [r["evaluate"] for r in s], "s--", label="masses + centroids")
    ns = np.array([r["n"] for r in s], float)
    axs[0].loglog(ns, s[-1]["full"] * ns / ns[-1], ":", color="gray", label="linear")
    axs[0].set_xlabel("sites (bunny00, 75K triangles)")
    axs[0].set_ylabel("seconds")
    axs[0].legend(fontsize=8)
    t = out["scaling_triangles"]
    axs[1].loglog([r["triangles"] for r in t], [r["full"] for r in t], "o-", label="full (with Hessian)")
    tr = np.array([r["triangles"] for r in t], float)
    axs[1].loglog(tr, t[-1]["full"] * tr / tr[-1], ":", color="gray", label="linear")
    axs[1].set_xlabel("triangles (bunny00 subdivided, 10K sites)")
    axs[1].legend(fontsize=8)
    fig.suptitle("one restricted power diagram evaluation (C call only)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(bc.RESULTS, "rpd_scaling.png"), dpi=110)


if __name__ == "__main__":
    try:
        main()
    except bc.BenchError as e:
        sys.exit(f"rpd_bench: error: {e}")
