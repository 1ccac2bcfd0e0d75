"""tiles_floor.py -- how far the tiled runner's sweeps can go below the tolerance their windows
are solved to (runner.WINDOW_TOLERANCE).

The sweeps alternate windows, each solving its free cells with its neighbours held; a window's
solve moves the masses of the cells it holds. This runs one tiled scatter (tiles_bench.py's
terrain, grid x grid quads, n samples, 4 x 4 tiles, 2 LocalCluster workers) with the check's
tolerance fixed and the windows' tolerance at several multiples of it, for a fixed number of
sweeps, and records the largest relative error before the first sweep and after each (or where
it converged).

usage: build/tiles-venv/bin/python bench/tiles_floor.py [--n 100000] [--grid 400]
           [--tolerance 1e-5] [--fractions 10,1,0.1] [--sweeps 6] [--out FILE]"""

import argparse
import json
import os
import re
import sys
import time

BENCH = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(BENCH), "addon"))

from capscatter_tiles import runner  # noqa: E402

import bench_common as bc  # noqa: E402
import tiles_bench  # noqa: E402  (its terrain)


def one_run(V, F, n, tiles, tolerance, fraction, sweeps):
    runner.WINDOW_TOLERANCE = fraction
    started = time.perf_counter()
    row = dict(window_tolerance=fraction * tolerance, check_tolerance=tolerance)
    try:
        result = runner.run_tiles(V, F, [n], tiles=tiles, workers=2, tolerance=tolerance, max_sweeps=sweeps)
        row.update(converged=True, sweep_errors=result.stats["sweep_errors"])
    except runner.TilesError as ex:
        found = re.search(r"before the first and after each: (.*)\)$", str(ex))
        row.update(converged=False, error=str(ex),
                   sweep_errors=[float(e) for e in found.group(1).split(", ")] if found else None)
    row["seconds"] = round(time.perf_counter() - started, 1)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--grid", type=int, default=400)
    ap.add_argument("--tiles", default="4x4")
    ap.add_argument("--tolerance", type=float, default=1e-5)
    ap.add_argument("--fractions", default="10,1,0.1")
    ap.add_argument("--sweeps", type=int, default=6)
    ap.add_argument("--out", default=os.path.join(bc.RESULTS, "tiles_floor.json"))
    args = ap.parse_args()
    V, F = tiles_bench.terrain(args.grid)
    tiles = tuple(int(t) for t in args.tiles.split("x"))
    rows = []
    for fraction in (float(f) for f in args.fractions.split(",")):
        rows.append(one_run(V, F, args.n, tiles, args.tolerance, fraction, args.sweeps))
        print(json.dumps(rows[-1]), flush=True)
    bc.save_json(args.out, dict(machine=bc.machine(), n=args.n, grid=args.grid, tiles=args.tiles,
                                sweeps=args.sweeps, load_average=os.getloadavg()[0], runs=rows))


if __name__ == "__main__":
    main()
