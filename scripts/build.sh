#!/usr/bin/env bash
# Configure and build into build/ (Release): build/lib/libcapscatter.so, build/bin/capscatter,
# the tests, the add-on's bundled library and its installable zip.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CAPSCATTER_BUILD:-$root/build}"
mkdir -p "$build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCAPSCATTER_SKIP_SOURCES= > "$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j"$(nproc)"
echo "[build] $build/lib/libcapscatter.so, $build/bin/capscatter"
