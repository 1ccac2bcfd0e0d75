#!/usr/bin/env python3
"""plot_features.py -- pictures of the adaptive and the feature-preserving runs:

  adaptive.png   bench/adaptive_bench.py's samples on fandisk and bunny00 (--density lfs)
  features.png   bench/feature_bench.py's samples on fandisk (60 degrees) and the CAD part (40)

Each sample is a dot coloured by the valence of its restricted power cell (`capscatter cells`
with the sample weights), on the mesh drawn in grey (orthographic view, back faces and the
samples on them left out, painter's order); feature curves on front faces in black. Run the two benchmarks
first; their outputs stay in bench/results/tmp/.

Needs matplotlib: scripts/plot_venv.sh makes build/plot-venv (pinned, bench/requirements-plot.txt);
usage: build/plot-venv/bin/python bench/plot_features.py"""

import os
import subprocess
import sys

import numpy as np

import bench_common as bc
sys.path.insert(0, os.path.join(bc.REPO, "tests", "python"))
import feature_criteria as fc  # noqa: E402
from cli_common import load_library  # noqa: E402

VALENCE_COLORS = {4: "#5e3c99", 5: "#2c7bb6", 6: "#1a9641", 7: "#fdae61", 8: "#d7191c"}
# Per mesh: the direction towards the viewer and the up direction.
VIEW = {"fandisk": ((0.41, -0.71, 0.57), (0, 0, 1)), "bunny00": ((0.35, 0.15, 1.0), (0, 1, 0)),
        "cad_part": ((0.53, -0.63, 0.57), (0, 0, 1))}


def rotation(view, up):
    """Rows: the screen's x, y and the viewing direction (towards the viewer)."""
    view = np.asarray(view, float) / np.linalg.norm(view)
    right = np.cross(up, view)
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(view, right), view])


def valences(mesh, samples):
    out = samples + ".cells.ply"
    if os.path.exists(out):
        os.remove(out)
    bc.check(bc.run_measured([bc.CLI, "cells", mesh, samples, "-o", out]), f"cells {samples}")
    return bc.ref.read_ply_points(out)["valence"].astype(int)


def draw(ax, mesh, samples, title, curves=None):
    from matplotlib.collections import LineCollection, PolyCollection
    V, F = bc.ref.read_off(mesh)
    name = os.path.basename(mesh)[:-4]
    R = rotation(*VIEW[name])
    P = (V - V.mean(0)) @ R.T
    n = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    front = n[:, 2] > 0
    order = np.argsort(P[F[front]].mean(1)[:, 2])
    shade = 0.55 + 0.4 * (n[front, 2] / np.maximum(np.linalg.norm(n[front], axis=1), 1e-300))[order]
    tris = P[F[front][order]][:, :, :2]
    ax.add_collection(PolyCollection(tris, facecolors=np.stack([shade] * 3, 1), edgecolors="none"))
    s = bc.ref.read_ply_points(samples)
    X = (np.stack([s["x"], s["y"], s["z"]], 1) - V.mean(0)) @ R.T
    N = np.stack([s["nx"], s["ny"], s["nz"]], 1) @ R.T
    val = valences(mesh, samples)
    seen = N[:, 2] > -0.2
    if curves is not None:  # the curves on a front face
        front_vertex_pairs = set()
        for t in F[front]:
            for k in range(3):
                front_vertex_pairs.add((min(t[k], t[(k + 1) % 3]), max(t[k], t[(k + 1) % 3])))
        shown = [e for e in curves if (min(e), max(e)) in front_vertex_pairs]
        segs = P[np.array(shown).reshape(-1, 2)][:, :, :2]
        ax.add_collection(LineCollection(segs, colors="k", linewidths=0.9))
    for v, c in VALENCE_COLORS.items():
        k = seen & (np.clip(val, 4, 8) == v)
        ax.scatter(X[k, 0], X[k, 1], s=3.5, c=c, linewidths=0, label=f"valence {v}" if v not in (4, 8)
                   else f"valence {'<=' if v == 4 else '>='} {v}", zorder=3)
    share = 100 * np.mean(val == 6)
    ax.set_title(f"{title}\nn = {len(val)}, valence 6: {share:.1f}%", fontsize=9)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.axis("off")


def figure(panels, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, len(panels), figsize=(6 * len(panels), 5.5))
    for ax, panel in zip(np.atleast_1d(axs), panels):
        draw(ax, *panel)
    handles, labels = np.atleast_1d(axs)[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, markerscale=3, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(out, dpi=130)
    print("wrote", out)


def need(path, bench):
    if not os.path.exists(path):
        raise bc.BenchError(f"{path} missing: run bench/{bench} first")
    return path


def main():
    L = load_library()
    adaptive = [(bc.mesh_file(m), need(os.path.join(bc.TMP, f"adaptive_{m}_5000.ply"), "adaptive_bench.py"),
                 f"{m}, adaptive (1 / lfs^2)") for m in ("fandisk", "bunny00")]
    figure(adaptive, os.path.join(bc.RESULTS, "adaptive.png"))
    panels = []
    for m, angle in (("fandisk", 60.0), ("cad_part", 40.0)):
        mesh = bc.mesh_file(m) if m != "cad_part" else need(os.path.join(bc.TMP, "cad_part.off"), "feature_bench.py")
        V, F = bc.ref.read_off(mesh)
        panels.append((mesh, need(os.path.join(bc.TMP, f"features_{m}_5000.ply"), "feature_bench.py"),
                       f"{m}, features at {angle:g} degrees", fc.feature_edges(L, V, F, angle)))
    figure(panels, os.path.join(bc.RESULTS, "features.png"))


if __name__ == "__main__":
    main()
