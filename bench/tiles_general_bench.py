"""tiles_general_bench.py -- tiled scatters of general meshes (addon/capscatter_tiles): closed
models tiled in the xy plane and in their principal frame.

usage: build/tiles-venv/bin/python bench/tiles_general_bench.py [--workers 1,2]
           [--data /usr/share/doc/libcgal-dev/data.tar.gz]

The models are CGAL's elk (2 x 2 tiles) and bunny (3 x 2 tiles), read from the CGAL package's
data archive (extracted to a temporary folder, never copied into the repository), with 2000
samples of capacity 1 and 150 of capacity 2, tolerance 1e-4. For each frame the run's outcome
(or its error), wall time per worker count, sweeps and their errors, the certificate's margin,
whether the bytes agree between worker counts, and the diagram of all samples on the whole
surface evaluated here. Writes bench/results/tiles_general.json and prints the markdown table of
bench/README.md."""

import argparse
import json
import os
import sys
import tarfile
import tempfile
import time

import numpy as np

BENCH = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(BENCH)
sys.path.insert(0, os.path.join(REPO, "addon"))

from capscatter_tiles import TilesError, files, run_tiles  # noqa: E402
from capscatter_tiles.binding import native  # noqa: E402

MODELS = (("elk", (2, 2)), ("bunny00", (3, 2)))
COUNTS, CAPS = [2000, 150], [1.0, 2.0]


def read_model(archive, name, folder):
    """(vertices, triangles) of data/meshes/NAME.off in the CGAL data archive."""
    member = "data/meshes/%s.off" % name
    with tarfile.open(archive) as tar:
        tar.extract(tar.getmember(member), folder)
    return files.read_off(os.path.join(folder, member))


def run(V, F, tiles, frame, workers):
    """(result or None, error text or None, wall seconds) of one run on a new LocalCluster."""
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        started = time.perf_counter()
        try:
            result = run_tiles(V, F, COUNTS, CAPS, tiles=tiles, seed=3, tolerance=1e-4, frame=frame,
                               client=client)
            return result, None, time.perf_counter() - started
        except TilesError as ex:
            return None, str(ex), time.perf_counter() - started


def measure(V, F, tiles, frame, worker_counts):
    row = {"frame": frame, "walls": [], "error": None}
    first = None
    for workers in worker_counts:
        result, error, wall = run(V, F, tiles, frame, workers)
        row["walls"].append(wall)
        if error is not None:
            row["error"] = error
            return row
        data = files.sample_ply_bytes(result)
        if first is None:
            first = (result, data)
        row["same_bytes"] = data == first[1]
    result = first[0]
    masses = native().Mesh(V, F).rpd(result.positions, result.weights)[0]
    row.update(sweeps=len(result.stats["sweep_errors"]) - 1, sweep_errors=result.stats["sweep_errors"],
               certificate_margin=result.stats["certificate_margin"],
               global_max_rel_error=float(np.max(np.abs(masses - result.capacities) / result.capacities)),
               check_vs_global=float(np.max(np.abs(masses - result.masses) / masses)),
               counts=np.bincount(result.groups).tolist(), tile_counts=result.stats["tile_counts"])
    return row


def table(models, worker_counts):
    lines = ["| model | triangles | tiles | frame | outcome | wall (%s workers) | sweeps | certificate margin | "
             "global max rel. error | same bytes |" % ", ".join(str(w) for w in worker_counts),
             "|---|---:|---|---|---|---|---:|---:|---:|---|"]
    for m in models:
        for r in m["runs"]:
            walls = ", ".join("%.0f s" % w for w in r["walls"])
            if r["error"]:
                lines.append("| %s | %d | %s | %s | error: %s | %s | | | | |" % (
                    m["model"], m["triangles"], m["tiles"], r["frame"], r["error"][:90], walls))
            else:
                lines.append("| %s | %d | %s | %s | converged | %s | %d | %.2f | %.2g | %s |" % (
                    m["model"], m["triangles"], m["tiles"], r["frame"], walls, r["sweeps"],
                    r["certificate_margin"], r["global_max_rel_error"], "yes" if r["same_bytes"] else "NO"))
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--workers", default="1,2")
    p.add_argument("--data", default="/usr/share/doc/libcgal-dev/data.tar.gz")
    a = p.parse_args()
    worker_counts = [int(w) for w in a.workers.split(",")]
    load = os.getloadavg()[0]
    models = []
    with tempfile.TemporaryDirectory() as folder:
        for name, tiles in MODELS:
            V, F = read_model(a.data, name, folder)
            entry = {"model": name, "triangles": len(F), "tiles": "%d x %d" % tiles, "runs": []}
            for frame in ("xy", "principal"):
                entry["runs"].append(measure(V, F, tiles, frame, worker_counts))
                print(name, frame, entry["runs"][-1], flush=True)
            models.append(entry)
    out = {"load_average_start": load, "load_average_end": os.getloadavg()[0], "counts": COUNTS,
           "capacities": CAPS, "models": models}
    with open(os.path.join(BENCH, "results", "tiles_general.json"), "w") as f:
        json.dump(out, f, indent=1)
    print("load average %.1f at the start, %.1f at the end (2 cores, shared)" % (load, out["load_average_end"]))
    print(table(models, worker_counts))


if __name__ == "__main__":
    main()
