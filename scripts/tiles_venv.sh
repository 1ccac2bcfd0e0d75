#!/usr/bin/env bash
# The Python environment of the tiled runner (addon/capscatter_tiles) and its tests:
# build/tiles-venv with the pinned packages of tests/tiles/requirements.txt (Dask distributed,
# numpy, pytest) on Debian's python3. Created when missing or when the requirements changed;
# prints the interpreter's path. A failed install fails (and removes the half-made venv).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CAPSCATTER_BUILD:-$root/build}"
venv="$build/tiles-venv"
req="$root/tests/tiles/requirements.txt"
stamp="$venv/requirements.sha256"
want="$(sha256sum "$req" | cut -d' ' -f1)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  rm -rf "$venv"
  echo "[tiles] creating $venv (pinned: $req)" >&2
  if ! { /usr/bin/python3 -m venv "$venv" &&
         "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$req"; } >"$build/tiles-venv.log" 2>&1; then
    echo "[tiles] error: could not create $venv (see $build/tiles-venv.log)" >&2
    tail -5 "$build/tiles-venv.log" >&2
    rm -rf "$venv"
    exit 1
  fi
  echo "$want" > "$stamp"
fi
echo "$venv/bin/python"
