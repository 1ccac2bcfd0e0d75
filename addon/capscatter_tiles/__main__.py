# SPDX-License-Identifier: GPL-2.0-or-later
"""python -m capscatter_tiles MESH.off -n N --tiles 4x4 -o OUT.ply [--scheduler ADDRESS]"""

import argparse
import json
import logging
import signal
import sys
import threading

from . import files
from .frame import FRAMES
from .runner import TilesCancelled, TilesError, run_tiles


def _groups(text):
    """CAP:COUNT,CAP:COUNT,... as in `capscatter sample --groups`."""
    caps, counts = [], []
    for part in text.split(","):
        cap, _, count = part.partition(":")
        caps.append(float(cap))
        counts.append(int(count))
    return caps, counts


def _tiles(text):
    c, _, r = text.lower().partition("x")
    return int(c), int(r)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m capscatter_tiles",
                                description="A tiled scatter on Dask distributed (one PLY, the "
                                            "format of capscatter sample).")
    p.add_argument("mesh", help="surface, ASCII OFF")
    p.add_argument("-o", "--output", required=True, help="OUT.ply")
    p.add_argument("-n", "--count", type=int, help="samples (one group)")
    p.add_argument("--groups", type=_groups, help="CAP:COUNT,... capacity groups")
    p.add_argument("--tiles", type=_tiles, default=(2, 2), help="COLUMNSxROWS (default 2x2)")
    p.add_argument("--frame", choices=FRAMES, default="auto",
                   help="the plane the tiles cut: xy, the principal axes of the surface's mass, or "
                        "auto (xy for a height field, else principal; the default)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tolerance", type=float, default=1e-4)
    p.add_argument("--halo", type=float, default=2.0,
                   help="window halo in spacings of the largest cells (default 2)")
    p.add_argument("--max-sweeps", type=int, default=30, help="sweeps before giving up (default 30)")
    p.add_argument("--threads", type=int, default=1, help="library threads per task")
    p.add_argument("--scheduler", help="address of a Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    p.add_argument("--stats", help="OUT.json: plan, sweeps, per-task time and memory")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    a = p.parse_args(argv)
    if (a.count is None) == (a.groups is None):
        p.error("give exactly one of -n and --groups")
    caps, counts = ([1.0], [a.count]) if a.groups is None else a.groups

    if not a.quiet:  # the runner's log: each check's largest error
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        logging.getLogger("capscatter_tiles").addHandler(handler)
        logging.getLogger("capscatter_tiles").setLevel(logging.INFO)

    def progress(phase, window, done, total):
        if not a.quiet:
            if window is None:
                print("%s: %d tasks started" % (phase, total), file=sys.stderr, flush=True)
            else:
                print("%s: %s done (%d/%d)" % (phase, window, done, total), file=sys.stderr, flush=True)
        return False

    # Ctrl-C and SIGTERM (how a job system stops a job) set the run's cancel event rather than
    # raising KeyboardInterrupt wherever the main thread happens to be (Dask's own code may
    # catch it); the runner looks at the event while it waits and stops the running tasks.
    cancel = threading.Event()
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda *_: cancel.set())

    try:
        vertices, triangles = files.read_off(a.mesh)
        result = run_tiles(vertices, triangles, counts, caps, tiles=a.tiles, seed=a.seed,
                           tolerance=a.tolerance, halo=a.halo, max_sweeps=a.max_sweeps,
                           threads=a.threads, frame=a.frame,
                           scheduler=a.scheduler, workers=a.workers, progress=progress, cancel=cancel)
        files.write_atomic(a.output, files.sample_ply_bytes(result))
        if a.stats:
            files.write_atomic(a.stats, json.dumps(result.stats, indent=1).encode())
    except (TilesCancelled, KeyboardInterrupt):
        print("capscatter_tiles: cancelled (nothing written)", file=sys.stderr)
        return 130
    except (TilesError, ValueError, OSError) as ex:
        print("capscatter_tiles: error: %s" % ex, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
