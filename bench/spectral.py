"""spectral.py -- blue-noise spectral analysis on a planar square (Ulichney 1987; the paper's
Fig. 11/12 bottom rows): radially averaged power spectrum and anisotropy, averaged over seeds.

usage: spectral.py [--n N] [--seeds K] [--methods a,b,...]
The domain is the unit square as a triangle mesh (32 x 32 quads). For a point set x_1..x_n in
[0,1]^2, the periodogram is P(k) = |sum_j exp(-2 pi i k . x_j)|^2 / n at integer frequencies
k in [-K, K]^2 (K = 4 sqrt(n)); on integer frequencies the square's own window transform
vanishes, so i.i.d. uniform points have E[P] = 1 (white) and no boundary leakage. P is averaged
over the seeds; the radial power is its mean over unit-width annuli |k| in [r - 1/2, r + 1/2)
and the anisotropy is 10 log10(variance / mean^2) over the annulus (dB; about -10 log10(K
periodograms) for an isotropic spectrum, i.e. lower is more isotropic).
Writes bench/results/spectral.json and bench/results/spectral.png."""

import argparse
import json
import os
import sys

import numpy as np

import bench_common as bc
import run_quality as rq


def square_mesh(m=32):
    g = np.linspace(0, 1, m + 1)
    X, Y = np.meshgrid(g, g, indexing="ij")
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    idx = lambda i, j: i * (m + 1) + j  # noqa: E731
    F = [t for i in range(m) for j in range(m)
         for t in ((idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)), (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)))]
    return V, np.array(F)


def periodogram(P, K):
    """P [n,2] in [0,1]^2 -> periodogram on [-K, K]^2 (separable: the sum over points of
    e_x(k_x) e_y(k_y) is a matrix product)."""
    k = np.arange(-K, K + 1)
    ex = np.exp(-2j * np.pi * np.outer(P[:, 0], k))  # [n, 2K+1]
    ey = np.exp(-2j * np.pi * np.outer(P[:, 1], k))
    S = ex.T @ ey
    return (np.abs(S) ** 2) / len(P)


def radial(Pk, K):
    k = np.arange(-K, K + 1)
    r = np.sqrt(k[:, None] ** 2 + k[None, :] ** 2)
    ring = np.rint(r).astype(int)
    radii = np.arange(1, K + 1)
    mean = np.array([Pk[ring == q].mean() for q in radii])
    var = np.array([Pk[ring == q].var() for q in radii])
    return radii, mean, 10 * np.log10(np.maximum(var, 1e-300) / np.maximum(mean, 1e-300) ** 2)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--methods", default="ours,ours_norandom,random,lloyd,blender_poisson")
    args = ap.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    V, F = square_mesh()
    case = bc.Case("square", "uniform", V, F)
    work = os.path.join(bc.TMP, "spectral")
    os.makedirs(work, exist_ok=True)
    K = int(4 * np.sqrt(args.n))
    out = dict(n=args.n, seeds=args.seeds, K=K, methods={}, machine=bc.machine())
    spectra, failures = {}, []
    for method in methods:
        acc = np.zeros((2 * K + 1, 2 * K + 1))
        v6, dmin = [], []
        try:
            for s in range(args.seeds):
                _, samples = rq.run_method(method, case, args.n, 100 + s, work)
                m = bc.metrics(case, samples)
                v6.append(m["valence_percent"].get("6", 0.0))
                dmin.append(m["delta_min"])
                if samples.endswith(".ply"):
                    d = bc.ref.read_ply_points(samples)
                    P = np.stack([d["x"], d["y"]], axis=1)
                else:
                    P = bc.ref.read_xyz(samples)[:, :2]
                acc += periodogram(P, K)
        except (bc.BenchError, OSError, ValueError, KeyError) as e:
            failures.append(f"{method}: {e}")
            print(f"spectral: {method} FAILED: {e}", flush=True)
            continue
        acc /= args.seeds
        c = K
        acc_noDC = acc.copy()
        acc_noDC[c, c] = np.nan
        radii, mean, aniso = radial(np.nan_to_num(acc_noDC, nan=0.0), K)
        spectra[method] = acc_noDC
        low = mean[radii < 0.5 * np.sqrt(args.n)].mean()
        out["methods"][method] = dict(radii=radii.tolist(), radial_power=mean.tolist(),
                                      anisotropy_db=aniso.tolist(), low_frequency_power=float(low),
                                      peak_power=float(mean.max()),
                                      peak_radius=int(radii[int(np.argmax(mean))]),
                                      valence6_percent=float(np.mean(v6)), delta_min=float(np.mean(dmin)))
        print(f"spectral: {method:<16} low-freq power {low:.3f}  peak {mean.max():.2f} at r={radii[np.argmax(mean)]}"
              f"  v6 {np.mean(v6):.1f}%  dmin {np.mean(dmin):.3f}", flush=True)
    bc.save_json(os.path.join(bc.RESULTS, "spectral.json"), out)
    plot(out, spectra)
    if failures:
        print("spectral: FAILED:\n  " + "\n  ".join(failures), file=sys.stderr)
        sys.exit(1)


def plot(out, spectra):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ms = list(out["methods"])
    if not ms:
        return
    K, n = out["K"], out["n"]
    fig = plt.figure(figsize=(3.2 * max(len(ms), 2), 6.6))
    gs = fig.add_gridspec(2, max(len(ms), 2))
    for i, m in enumerate(ms):
        ax = fig.add_subplot(gs[0, i])
        img = np.log10(np.clip(np.nan_to_num(spectra[m], nan=1.0), 1e-3, None))
        ax.imshow(img, cmap="gray", vmin=-1.5, vmax=1.0, extent=[-K, K, -K, K])
        ax.set_title(m, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    half = max(len(ms), 2) // 2
    ax = fig.add_subplot(gs[1, :half])
    for m in ms:
        d = out["methods"][m]
        ax.plot(np.array(d["radii"]) / np.sqrt(n), d["radial_power"], label=m, lw=1)
    ax.set_xlabel("frequency / sqrt(n)")
    ax.set_ylabel("radial power")
    ax.set_ylim(0, None)
    ax.legend(fontsize=7)
    ax.set_title(f"radially averaged power spectrum (n={n}, {out['seeds']} seeds)", fontsize=9)
    ax = fig.add_subplot(gs[1, half:])
    for m in ms:
        d = out["methods"][m]
        ax.plot(np.array(d["radii"]) / np.sqrt(n), d["anisotropy_db"], label=m, lw=1)
    ax.set_xlabel("frequency / sqrt(n)")
    ax.set_ylabel("anisotropy (dB)")
    ax.set_title("anisotropy", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(bc.RESULTS, "spectral.png"), dpi=110)


if __name__ == "__main__":
    main()
