#!/usr/bin/env bash
# bench/cgal_insertion.sh — time CGAL's regular-triangulation insertion alone (sequential and
# CGAL's Parallel_tag) for 10K and 100K random surface points of bunny00; writes
# bench/results/cgal_insertion.json. Builds bench/cgal/cgal_insertion.cpp with the system's
# CGAL/TBB into bench/results/tmp/ (needs g++, libcgal-dev, libtbb-dev).
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
tmp="$here/results/tmp"
mkdir -p "$tmp"
g++ -O3 -DNDEBUG -DCGAL_LINKED_WITH_TBB -std=c++17 -frounding-math "$here/cgal/cgal_insertion.cpp" \
  -o "$tmp/cgal_insertion" -ltbb -ltbbmalloc -lgmp -lmpfr
/usr/bin/python3 - "$here" "$tmp" <<'PY'
import json, os, subprocess, sys
import numpy as np
here, tmp = sys.argv[1:3]
sys.path.insert(0, here)
import bench_common as bc
V, F = bc.ref.read_off(bc.mesh_file("bunny00"))
rng = np.random.default_rng(42)
rows = []
for n in (10_000, 100_000):
    pts = os.path.join(tmp, f"bunny00_{n}.bin")
    np.ascontiguousarray(bc.sample_by_density(V, F, np.ones(len(V)), n, rng), np.float64).tofile(pts)
    out = subprocess.run([os.path.join(tmp, "cgal_insertion"), pts, "5" if n <= 10_000 else "3"],
                         capture_output=True, text=True, check=True).stdout
    row = json.loads(out)
    row["load_average"] = os.getloadavg()[0]
    rows.append(row)
    print(f"CGAL Regular_triangulation_3 insertion, bunny00 n={n}: sequential {row['sequential_ms']:.1f} ms, "
          f"Parallel_tag {row['parallel_tag_ms']:.1f} ms, sequential into the Parallel_tag structure "
          f"{row['parallel_tag_structure_sequential_ms']:.1f} ms", flush=True)
bc.save_json(os.path.join(here, "results", "cgal_insertion.json"), dict(machine=bc.machine(), cases=rows))
PY
