#!/usr/bin/env bash
# The README's first command: install what is needed, build, and run the main job (a real scatter
# in Blender on the bundled default scene, saved as a .blend with a rendered preview PNG).
#   scripts/setup.sh            install + build + main job
#   scripts/setup.sh --no-run   install + build only
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_deps.sh"
mkdir -p "$root/build"
"$root/scripts/build.sh"
if [ "${1:-}" != "--no-run" ]; then
  "$root/blend_examples/run_default.sh"
fi
