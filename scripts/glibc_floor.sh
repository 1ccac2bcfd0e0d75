#!/usr/bin/env bash
# The oldest glibc and libstdc++ that the shipped native code needs: the highest GLIBC_ and
# GLIBCXX_ symbol versions (objdump -T) over every shared object in a folder (default: the
# add-on's lib/ inside the built zip). Prints "glibc 2.NN" and "libstdc++ GLIBCXX_3.4.NN".
#   scripts/glibc_floor.sh [FOLDER]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="${1:-}"
if [ -z "$dir" ]; then
  zip="$(ls "${CAPSCATTER_BUILD:-$root/build}"/dist/capacity_scatter-*.zip | tail -n1)"
  dir="$(mktemp -d)"
  trap 'rm -rf "$dir"' EXIT
  (cd "$dir" && cmake -E tar xf "$zip")
  dir="$dir/capacity_scatter/lib"
fi
versions="$(find "$dir" -name '*.so*' -type f -exec objdump -T {} + \
            | grep -o '\bGLIBC\(XX\)\?_[0-9.]*' | sort -u)"
glibc="$(grep '^GLIBC_' <<< "$versions" | sed 's/^GLIBC_//' | sort -V | tail -n1)"
cxx="$(grep '^GLIBCXX_' <<< "$versions" | sort -V | tail -n1)"
echo "glibc $glibc"
echo "libstdc++ ${cxx:-none}"
