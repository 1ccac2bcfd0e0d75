#!/bin/sh
# The project's main job: given a built library, build the default example scene (terrain with
# a vertex-painted clearing and three sizes of rocks), scatter it with the add-on, save the
# .blend and render the preview PNG (Cycles, CPU, background mode). Prints the output paths.
#   blend_examples/run_default.sh [--scene terrain|sculpture|all] [--samples N] ...
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
BLENDER=${BLENDER:-blender}
if [ -z "${CAPSCATTER_LIBRARY:-}" ] && [ ! -f "$ROOT/addon/capacity_scatter/lib/libcapscatter.so" ]; then
  if [ -f "$ROOT/build/lib/libcapscatter.so" ]; then
    CAPSCATTER_LIBRARY="$ROOT/build/lib/libcapscatter.so"
    export CAPSCATTER_LIBRARY
  else
    echo "run_default.sh: libcapscatter.so not found: build first (cmake -S . -B build && cmake --build build)" >&2
    exit 1
  fi
fi
case " $* " in
  *" --scene "*) ;;
  *) set -- --scene terrain "$@" ;;
esac
# The preview goes next to the .blend in blend_examples/out/ (gitignored), so running the main
# job never touches the committed previews; regenerate those with make_examples.py directly.
case " $* " in
  *" --preview-dir "*) ;;
  *) set -- --preview-dir "$HERE/out" "$@" ;;
esac
exec "$BLENDER" -b --factory-startup --python-exit-code 1 -P "$HERE/make_examples.py" -- "$@"
