"""plot_quality.py -- plots of bench/results/quality_*.json:

  capacity_variance.png  relative capacity variance vs n on bunny00, per density (the paper's
                         Fig. 13), one line per method
  time.png               time vs n per method (bunny00)
  capacity_error.png     sampled points on a mesh coloured by their cell's relative capacity
                         error |m_i - t_i| / t_i (log colour scale, shared by all panels), for
                         our sampler and the peers, from `capscatter metrics --cells`

usage: plot_quality.py [QUALITY.json] [--picture-mesh bunny00] [--picture-n 10000]"""

import argparse
import glob
import json
import os
import subprocess

import numpy as np

import bench_common as bc

COLORS = {"ours": "C3", "ours_norandom": "C1", "random": "C7", "lloyd": "C0",
          "blender_random": "C2", "blender_poisson": "C4"}
LABELS = {"ours": "ours", "ours_norandom": "ours, no randomness", "random": "random by density",
          "lloyd": "Lloyd CVT", "blender_random": "Blender GN random",
          "blender_poisson": "Blender GN Poisson disk"}


def ok(records):
    return [r for r in records if "metrics" in r]


def plot_variance(records, out, mesh="bunny00"):
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, density in zip(axs, ("uniform", "painted")):
        for method in COLORS:
            rs = [r for r in records if r["method"] == method and r["density"] == density and r["mesh"] == mesh]
            ns = sorted({r["n"] for r in rs})
            if not ns:
                continue
            y = [np.exp(np.mean([np.log(max(r["metrics"]["capacity_variance"], 1e-300))
                                 for r in rs if r["n"] == n])) for n in ns]
            ax.loglog(ns, y, "o-", color=COLORS[method], label=LABELS[method])
        ax.set_title(f"{density} density", fontsize=10)
        ax.set_xlabel("n")
        ax.grid(True, which="both", lw=0.3)
    axs[0].set_ylabel("relative capacity variance\n(1/M) sqrt(mean (m_i - t_i)^2)")
    axs[0].legend(fontsize=7)
    fig.suptitle(f"capacity variance vs n on {mesh} (paper Fig. 13)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def plot_time(records, out, mesh="bunny00"):
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, density in zip(axs, ("uniform", "painted")):
        for method in COLORS:
            rs = sorted([r for r in records if r["method"] == method and r["density"] == density and r["mesh"] == mesh],
                        key=lambda r: r["n"])
            if rs:
                ax.loglog([r["n"] for r in rs], [r["time"] for r in rs], "o-", color=COLORS[method],
                          label=LABELS[method])
        ax.set_title(f"{mesh}, {density} density", fontsize=10)
        ax.set_xlabel("n")
        ax.grid(True, which="both", lw=0.3)
    axs[0].set_ylabel("seconds")
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def plot_error_picture(records, out, mesh, n):
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    rs = [r for r in records if r["mesh"] == mesh and r["n"] == n and r["density"] == "uniform"]
    order = [m for m in COLORS if any(r["method"] == m for r in rs)]
    if not order:
        return False
    case = bc.Case(mesh, "uniform")
    panels = []
    for m in order:
        r = next(r for r in rs if r["method"] == m)
        cells = os.path.join(bc.TMP, f"cells_{mesh}_{n}_{m}.ply")
        p = subprocess.run([bc.CLI, "metrics", case.path, os.path.join(bc.REPO, r["samples"]), "--cells", cells],
                           capture_output=True, text=True)
        if p.returncode != 0:
            continue
        c = bc.ref.read_ply_points(cells)
        P = np.stack([c["x"], c["y"], c["z"]], axis=1)
        panels.append((m, P, np.abs(c["rel_error"])))
    if not panels:
        return False
    # view: the mesh's two main axes (PCA), points sorted back to front by the third
    Vc = case.V - case.V.mean(axis=0)
    _, _, Wt = np.linalg.svd(Vc[:: max(1, len(Vc) // 20000)], full_matrices=False)
    lo = 1e-9
    hi = max(max(e.max() for _, _, e in panels), 1e-3)
    cols = min(3, len(panels))
    rows = (len(panels) + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False)
    for ax in axs.ravel()[len(panels):]:
        ax.axis("off")
    axs = axs.ravel()[:len(panels)]
    for ax, (m, P, e) in zip(axs, panels):
        Q = (P - case.V.mean(axis=0)) @ Wt.T
        idx = np.argsort(Q[:, 2])
        sc = ax.scatter(Q[idx, 0], Q[idx, 1], c=np.clip(e[idx], lo, None), s=0.8, cmap="turbo",
                        norm=LogNorm(vmin=lo, vmax=hi), linewidths=0)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.set_title(f"{LABELS[m]}\nmax {e.max():.1e}", fontsize=8)
    fig.colorbar(sc, ax=list(axs), shrink=0.8, label="|m_i - t_i| / t_i")
    fig.suptitle(f"{mesh}, n = {n}: cell capacity error per sample", fontsize=10)
    fig.savefig(out, dpi=120)
    return True


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input", nargs="?")
    ap.add_argument("--picture-mesh", default="bunny00")
    ap.add_argument("--picture-n", type=int, default=10000)
    args = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    if args.input:
        with open(args.input) as f:
            recs = ok(json.load(f)["records"])
    else:
        recs = ok(bc.quality_results()[0])
        if not recs:
            raise SystemExit("plot_quality: no bench/results/quality_*.json (run bench/run_all.sh)")
    plot_variance(recs, os.path.join(bc.RESULTS, "capacity_variance.png"))
    plot_time(recs, os.path.join(bc.RESULTS, "time.png"))
    plot_error_picture(recs, os.path.join(bc.RESULTS, "capacity_error.png"), args.picture_mesh, args.picture_n)


if __name__ == "__main__":
    main()
