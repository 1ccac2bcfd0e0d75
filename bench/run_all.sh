#!/usr/bin/env bash
# bench/run_all.sh — regenerate every benchmark number and plot of the README.
#
#   bench/run_all.sh            quick set (a few minutes): elk + bunny00, n = 1K and 10K
#   bench/run_all.sh --full     elk, bunny00, armadillo, fandisk; n = 1K .. 100K; 1M samples on
#                               the 1M-triangle terrain (long)
#   bench/run_all.sh --methods ours,random     only these methods (others' results are kept)
#   bench/run_all.sh --full --meshes bunny00 --counts 1000,100000   a subset of the full set
#   bench/run_all.sh --readme   also rewrite the README block between the BENCH markers
# Quality results of the quick and the full set are kept in separate files and merged for the
# tables and plots (for the same mesh, density, n and method the file written last wins).
#
# Needs the build (build/bin/capscatter, build/lib/libcapscatter.so; CAPSCATTER_BUILD overrides),
# /usr/bin/python3 with numpy and matplotlib, and blender for the Blender peers. Each part runs
# even if an earlier one failed; the script exits non-zero if any failed, naming it.
set -u
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(dirname "$here")"
py=/usr/bin/python3
full=()
methods=()
readme=0
while [ $# -gt 0 ]; do
  case "$1" in
    --full) full=(--full) ;;
    --methods) methods+=(--methods "$2"); shift ;;
    --meshes) methods+=(--meshes "$2"); shift ;;
    --counts) methods+=(--counts "$2"); shift ;;
    --readme) readme=1 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "run_all.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
export CAPSCATTER_BUILD="${CAPSCATTER_BUILD:-$repo/build}"
if [ ! -x "$CAPSCATTER_BUILD/bin/capscatter" ]; then
  echo "run_all.sh: $CAPSCATTER_BUILD/bin/capscatter not found: build first (see README)" >&2
  exit 1
fi
$py -c "import numpy, matplotlib" 2>/dev/null || {
  echo "run_all.sh: /usr/bin/python3 needs numpy and matplotlib (apt-get install python3-numpy python3-matplotlib)" >&2
  exit 1
}
mkdir -p "$here/results"
cd "$here"
failed=()
step() {
  echo "== $*"
  "$@" || failed+=("$*")
}
step $py rpd_bench.py "${full[@]}"
step $py rpd_phases.py
step "$here/cgal_insertion.sh"
step $py run_quality.py "${full[@]}" "${methods[@]}"
step $py spectral.py $([ ${#full[@]} -gt 0 ] && echo --seeds 10)
step $py plot_quality.py
step $py pcf.py
step $py sampler_bench.py  # always whole: the README shows its 100K row
step $py adaptive_bench.py
step $py terrain_bench.py $([ ${#full[@]} -gt 0 ] && echo --million)
step $py feature_bench.py
step $py feature_sweep.py
# Hold-out sets: CGAL meshes not used to tune the feature or adaptive sampling.
holdout_features=pinion_small,itemb,dragknob,mushroom,cylinder,boeing,P,hedra,corner_with_sharp_edge,cube-ouvert,oblong,holes,handle,fold,three_peaks,cheese-box,beam,prim
holdout_organic=camel,cow,elephant,homer,lion,pig,triceratops,bull,mannequin-devil,nefertiti,femur,hand,head,bear,man,helmet,knot,double-torus-example,eight
step $py feature_sweep.py --meshes $holdout_features --seeds 2 --out "$here/results/feature_holdout.json"
step $py feature_sweep.py --meshes $holdout_organic --sizes 3000 --seeds 2 --angle 0 --density lfs \
  --out "$here/results/adaptive_holdout.json"
step "$("$repo/scripts/plot_venv.sh")" plot_features.py  # matplotlib pinned in build/plot-venv
if command -v blender >/dev/null; then
  step blender -b --factory-startup --python-exit-code 1 -P "$here/addon_overhead.py"
fi
if [ $readme = 1 ]; then
  step $py make_readme_tables.py --readme "$repo/README.md"
else
  $py make_readme_tables.py > "$here/results/README_block.md" && echo "== tables: bench/results/README_block.md"
fi
if [ ${#failed[@]} -gt 0 ]; then
  printf 'run_all.sh: FAILED: %s\n' "${failed[@]}" >&2
  exit 1
fi
echo "run_all.sh: done; results in bench/results/"
