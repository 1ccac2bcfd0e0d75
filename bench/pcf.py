"""pcf.py -- blue-noise analysis ON THE SURFACE: the pair correlation function (PCF) of the
point sets that run_quality.py produced on a curved mesh (default bunny00, uniform density,
n = 10000), for every method.

usage: pcf.py [QUALITY.json] [--mesh bunny00] [--n 10000]

The spectrum of a point set on a curved surface has no global Fourier basis (the paper uses Wei
and Wang's differential domain analysis for it, which we do not implement); the PCF is the
spatial-domain statistic that carries the same information for isotropic patterns and is
well defined on a surface (Oztireli and Gross 2012). Estimator, with r in units of the
hexagonal spacing s = sqrt(2A / (sqrt(3) n)):
    g(r) = A / (n (n - 1)) * sum_{i != j} k_sigma(r - d_ij) / (2 pi r),
k_sigma a Gaussian of width sigma = 0.05 s, d_ij the Euclidean distance (close to the geodesic
one for r up to a few spacings on a smooth surface; curvature shifts g by O((r / R)^2)).
g = 1 for i.i.d. uniform points; blue noise has g ~ 0 below its minimum distance and a peak
near the typical spacing. Writes bench/results/pcf.json and pcf.png."""

import argparse
import json
import math
import os

import numpy as np

import bench_common as bc
import plot_quality as pq


def pair_distances(P, rmax):
    """All pair distances below rmax (each unordered pair once), by a uniform grid of cell
    size rmax: candidate pairs lie in the same or neighbouring cells."""
    lo = P.min(axis=0)
    cell = np.floor((P - lo) / rmax).astype(np.int64)
    dims = cell.max(axis=0) + 1
    key = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
    order = np.argsort(key, kind="stable")
    skey = key[order]
    out = []
    offs = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    for a, b, c in offs:
        nb = cell + np.array([a, b, c])
        valid = ((nb >= 0) & (nb < dims)).all(axis=1)
        nkey = (nb[:, 0] * dims[1] + nb[:, 1]) * dims[2] + nb[:, 2]
        start = np.searchsorted(skey, nkey, side="left")
        end = np.searchsorted(skey, nkey, side="right")
        cnt = np.where(valid, end - start, 0)
        if cnt.sum() == 0:
            continue
        i = np.repeat(np.arange(len(P)), cnt)
        j = order[np.repeat(start, cnt) + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))]
        keep = j > i
        i, j = i[keep], j[keep]
        d = np.linalg.norm(P[i] - P[j], axis=1)
        out.append(d[d < rmax])
    return np.concatenate(out) if out else np.empty(0)


def pcf(P, area, rmax_units=3.0, sigma_units=0.05, bins=300):
    n = len(P)
    s = math.sqrt(2 * area / (math.sqrt(3) * n))
    d = pair_distances(P, (rmax_units + 4 * sigma_units) * s) / s
    r = np.linspace(0.1, rmax_units, bins)  # below 0.1 s the kernel smoothing dominates
    g = np.zeros(bins)
    for k in range(0, bins, 50):  # kernel sum in blocks
        rr = r[k:k + 50, None]
        g[k:k + 50] = (np.exp(-0.5 * ((rr - d[None, :]) / sigma_units) ** 2).sum(axis=1)
                       / (sigma_units * math.sqrt(2 * math.pi)))
    # area in units of s^2; every unordered pair counts twice in sum_{i != j}
    g = (area / s ** 2) / (n * (n - 1)) * 2 * g / (2 * math.pi * r)
    return r, g


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input", nargs="?")
    ap.add_argument("--mesh", default="bunny00")
    ap.add_argument("--n", type=int, default=10000)
    args = ap.parse_args()
    if args.input:
        with open(args.input) as f:
            allrecs = json.load(f)["records"]
    else:
        allrecs = bc.quality_results()[0]
    recs = [r for r in allrecs if r["mesh"] == args.mesh and r["n"] == args.n
            and r["density"] == "uniform" and "samples" in r]
    if not recs:
        raise SystemExit(f"pcf: no uniform {args.mesh} n={args.n} results in the quality JSON")
    case = bc.Case(args.mesh, "uniform")
    out = dict(mesh=args.mesh, n=args.n, methods={}, machine=bc.machine())
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    for m in pq.COLORS:
        r = next((x for x in recs if x["method"] == m), None)
        if not r:
            continue
        path = os.path.join(bc.REPO, r["samples"])
        if not os.path.exists(path):
            continue
        if path.endswith(".ply"):
            d = bc.ref.read_ply_points(path)
            P = np.stack([d["x"], d["y"], d["z"]], axis=1)
        else:
            P = bc.ref.read_xyz(path)
        rr, g = pcf(P, case.area)
        first = rr[np.argmax(g > 0.5)] if (g > 0.5).any() else float("nan")
        out["methods"][m] = dict(r=rr.tolist(), g=g.tolist(), peak=float(g.max()), peak_r=float(rr[np.argmax(g)]),
                                 r_half=float(first))
        ax.plot(rr, g, color=pq.COLORS[m], label=pq.LABELS[m], lw=1.2)
        print(f"pcf: {m:<16} peak {g.max():.2f} at r = {rr[np.argmax(g)]:.2f} s, g > 0.5 from r = {first:.2f} s")
    ax.axhline(1, color="gray", lw=0.5)
    ax.set_xlabel("r / hexagonal spacing")
    ax.set_ylabel("pair correlation g(r)")
    ax.set_title(f"pair correlation on the surface: {args.mesh}, n = {args.n}, uniform density", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(bc.RESULTS, "pcf.png"), dpi=110)
    bc.save_json(os.path.join(bc.RESULTS, "pcf.json"), out)


if __name__ == "__main__":
    main()
