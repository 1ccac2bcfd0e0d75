#!/usr/bin/env bash
# scripts/plot_venv.sh — build/plot-venv: Debian's python3 (its numpy) plus the pinned matplotlib of
# bench/requirements-plot.txt, for bench/plot_features.py. Prints the venv's python.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${CAPSCATTER_BUILD:-$root/build}/plot-venv"
req="$root/bench/requirements-plot.txt"
if [ ! -x "$venv/bin/python" ] || ! cmp -s "$req" "$venv/requirements-plot.txt"; then
  /usr/bin/python3 -m venv --system-site-packages "$venv"
  "$venv/bin/pip" install -q -r "$req"
  cp "$req" "$venv/requirements-plot.txt"
fi
echo "$venv/bin/python"
