#!/bin/sh
# Runs the add-on tests with pytest inside Blender's Python (background mode).
#   tests/blender/run.sh [pytest args...]
# Uses addon/capacity_scatter/lib/libcapscatter.so (copied there by the CMake build); falls back
# to build/lib/libcapscatter.so, or $CAPSCATTER_LIBRARY if set. Exits non-zero on failure.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
BLENDER=${BLENDER:-blender}
if [ -z "${CAPSCATTER_LIBRARY:-}" ] && [ ! -f "$ROOT/addon/capacity_scatter/lib/libcapscatter.so" ] \
   && [ -f "$ROOT/build/lib/libcapscatter.so" ]; then
  CAPSCATTER_LIBRARY="$ROOT/build/lib/libcapscatter.so"
  export CAPSCATTER_LIBRARY
fi
exec "$BLENDER" -b --factory-startup --python-exit-code 1 -P "$HERE/run_pytest.py" -- "$@"
