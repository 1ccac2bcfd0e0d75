#!/usr/bin/env bash
# The README's test command: install + build if needed, then run ALL tests:
#   1. native GoogleTest suite (ctest)      2. CLI / reference tests (pytest, Debian's python3)
#   3. add-on logic without Blender (pytest)  4. the zip's native code, self-contained (pytest)
#   4b. the tiled runner on Dask (pytest in build/tiles-venv, scripts/tiles_venv.sh: a
#      LocalCluster, and a scheduler + two workers on 127.0.0.1, one killed mid-run)
#   5. Blender add-on tests: pytest in every Blender of this machine's matrix (Debian's blender,
#      windowed tests under Xvfb; PyPI's bpy LTS and 5.x in venvs under build/blender-venvs/),
#      see tests/blender/run.sh
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export CAPSCATTER_BUILD="${CAPSCATTER_BUILD:-$root/build}"
"$root/scripts/install_deps.sh" || exit 1
mkdir -p "$CAPSCATTER_BUILD"
"$root/scripts/build.sh" || exit 1

status=0
# The time each stage took, printed when the next one starts, and the whole run's at the end.
stage_start=$SECONDS
stage() {
  echo "[time] $((SECONDS - stage_start)) s"
  stage_start=$SECONDS
  if [ -n "${1:-}" ]; then echo "=== $1"; fi
}
echo "[time] install and build: $SECONDS s"
echo "=== native tests (ctest)"
(cd "$CAPSCATTER_BUILD" && ctest --output-on-failure -j2) || status=1

stage "CLI and reference tests (pytest)"
/usr/bin/python3 -m pytest -q "$root/tests/python" || status=1

stage  # the script prints its own heading
"$root/scripts/test_hostile.sh" || status=1  # sanitizer build and native tests, fuzz targets

stage "add-on logic without Blender (pytest)"
/usr/bin/python3 -m pytest -q "$root/tests/addon" || status=1

stage "tiled runner on Dask (pytest in build/tiles-venv)"
if tiles_python="$("$root/scripts/tiles_venv.sh")"; then
  "$tiles_python" -m pytest -q -p no:cacheprovider "$root/tests/tiles" || status=1
else
  status=1
fi

stage "packaged native code (pytest: NEEDED allow-list, loads in a bare chroot)"
/usr/bin/python3 -m pytest -q "$root/tests/packaging" || status=1

stage "Blender add-on tests (pytest in each Blender of tests/blender/run.sh --list)"
"$root/tests/blender/run.sh" || status=1

echo "[time] $((SECONDS - stage_start)) s; whole run $SECONDS s"
if [ $status -eq 0 ]; then echo "=== all test suites passed"; else echo "=== SOME TESTS FAILED"; fi
exit $status
