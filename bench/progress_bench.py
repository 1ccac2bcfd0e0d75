#!/usr/bin/env python3
"""How often the sampler reports progress, and how soon a cancel takes effect, at 100K samples:
what the modal Scatter's status bar and Esc depend on.

    /usr/bin/python3 bench/progress_bench.py [--count 100000] [--grid 256] [--cancel-after 5]
        [--output bench/results/progress.json]

The surface is the add-on benchmark's terrain (grid x grid quads, 100 x 100 units, displaced),
two groups (80% capacity 1, 20% capacity 4), the add-on's default options, through the add-on's
own ctypes binding (addon/capacity_scatter/native.py) with $CAPSCATTER_BUILD's library.
1. A full run: the gaps between consecutive progress reports (from the call to the first report,
   between reports, from the last report to the return), their maximum and 95th percentile, and
   the work between the two reports of the longest gap.
2. A run cancelled --cancel-after seconds in (a timer thread sets the flag the callback
   returns, as the modal operator's Esc does): the time from setting the flag to the return.
Wall-clock figures: on a shared machine they vary with its load (recorded in the output)."""

import argparse
import json
import os
import platform
import sys
import threading
import time
import types

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
os.environ.setdefault("CAPSCATTER_LIBRARY", os.path.join(BUILD, "lib", "libcapscatter.so"))
_package = types.ModuleType("capacity_scatter")   # the binding alone, without bpy
_package.__path__ = [os.path.join(ROOT, "addon", "capacity_scatter")]
sys.modules.setdefault("capacity_scatter", _package)
from capacity_scatter import native  # noqa: E402


def terrain(g):
    xs = np.linspace(-50.0, 50.0, g + 1)
    X, Y = np.meshgrid(xs, xs)
    V = np.c_[X.ravel(), Y.ravel(), (3 * np.sin(X / 7) * np.cos(Y / 9)).ravel()]
    j, i = np.mgrid[0:g, 0:g]
    a = (j * (g + 1) + i).ravel()
    T = np.concatenate([np.c_[a, a + 1, a + g + 2], np.c_[a, a + g + 2, a + g + 1]])
    return V, T.astype(np.int32)


def run(mesh, counts, cancel_after=None):
    stamps = []
    flag = threading.Event()
    flagged = []

    def progress(phase, fraction):
        stamps.append((time.perf_counter(), phase))
        return flag.is_set()

    def set_flag():
        flagged.append(time.perf_counter())
        flag.set()

    timer = None
    if cancel_after is not None:
        timer = threading.Timer(cancel_after, set_flag)
    t0 = time.perf_counter()
    if timer:
        timer.start()
    status, stats = 0, {}
    try:
        stats = native.sample(mesh, counts, [1.0, 4.0], seed=1, progress=progress).stats
    except native.NativeError as ex:
        status = ex.status
    t1 = time.perf_counter()
    if timer:
        timer.cancel()
    return t0, t1, stamps, flagged, status, stats


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--count", type=int, default=100000)
    p.add_argument("--grid", type=int, default=256)
    p.add_argument("--cancel-after", type=float, default=5.0)
    p.add_argument("--output", default=os.path.join(HERE, "results", "progress.json"))
    args = p.parse_args()
    if native.load() is None:
        sys.exit("progress_bench: " + native.load_error())
    mesh = native.Mesh(*terrain(args.grid))
    counts = [int(args.count * 0.8), args.count - int(args.count * 0.8)]
    load_before = os.getloadavg()[0]

    t0, t1, stamps, _, status, stats = run(mesh, counts)
    if status != 0:
        sys.exit("progress_bench: the full run failed with status %d" % status)
    times = [t0] + [t for t, _ in stamps] + [t1]
    labels = ["start"] + [ph for _, ph in stamps] + ["return"]
    gaps = np.diff(times)
    k = int(np.argmax(gaps))
    full = {"seconds": t1 - t0, "reports": len(stamps),
            "rpd_evaluations": stats.get("rpd_evaluations"),
            "max_gap_seconds": float(gaps.max()),
            "p95_gap_seconds": float(np.percentile(gaps, 95)),
            "median_gap_seconds": float(np.median(gaps)),
            "longest_gap_between": [labels[k], labels[k + 1]]}

    c0, c1, cstamps, flagged, cstatus, _ = run(mesh, counts, args.cancel_after)
    cancel = {"status": native.STATUS_NAMES.get(cstatus, cstatus),
              "cancel_requested_after_seconds": (flagged[0] - c0) if flagged else None,
              "latency_seconds": (c1 - flagged[0]) if flagged else None,
              "reports": len(cstamps)}
    mesh.close()
    out = {"samples": args.count, "triangles": 2 * args.grid ** 2, "platform": platform.platform(),
           "cpus": os.cpu_count(), "load_average_before": load_before,
           "load_average_after": os.getloadavg()[0], "full_run": full, "cancelled_run": cancel}
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as f:
        json.dump(out, f, indent=2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
