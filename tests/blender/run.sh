#!/usr/bin/env bash
# Runs the add-on's pytest suite in every Blender of this machine's matrix, one after another;
# each prints its own pytest summary line, and any failure (a test, or a Blender that cannot be
# installed or imported) makes the exit status non-zero.
#
#   tests/blender/run.sh [pytest args...]            every Blender of the matrix
#   CAPSCATTER_BLENDERS="debian bpy-4.5" tests/blender/run.sh -k zip     only these
#   tests/blender/run.sh --list                      print the matrix and exit
#
# The Blenders:
#   debian   Debian's `blender` package (BLENDER=/path/to/blender overrides), background mode;
#            the windowed tests (panels, modal operator) run it under xvfb-run.
#   bpy-X.Y  PyPI's bpy (Blender as a Python module), pinned by requirements/bpy-X.Y.txt and
#            installed into build/blender-venvs/bpy-X.Y/ (created when missing or when the
#            requirements file changed, reused otherwise). bpy has no window: the tests marked
#            `windowed` are deselected there, and the run says so.
# A requirements file names the Python it needs ("# python: 3.11") and the Debian releases
# whose matrix it belongs to ("# debian: 12"; "# debian-if-python: 13" = there too when that
# Python is installed). Debian 12's python3 is 3.11 (bpy 4.2, 4.5, 5.0; bpy 5.3 needs a 3.13,
# e.g. pyenv's), Debian 13's is 3.13.
#
# The add-on's library: addon/capacity_scatter/lib/libcapscatter.so (the CMake build copies it
# there), else build/lib/libcapscatter.so, or $CAPSCATTER_LIBRARY.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${CAPSCATTER_BUILD:-$root/build}"
venvs="$build/blender-venvs"

if [ -z "${CAPSCATTER_LIBRARY:-}" ] && [ ! -f "$root/addon/capacity_scatter/lib/libcapscatter.so" ] \
   && [ -f "$build/lib/libcapscatter.so" ]; then
  export CAPSCATTER_LIBRARY="$build/lib/libcapscatter.so"
fi

debian_release() { cut -d. -f1 /etc/debian_version 2>/dev/null || echo unknown; }

# header FILE KEY -> the value of "# KEY: value" in a requirements file
header() { sed -n "s/^# $2: *//p" "$1" | head -n1; }

# find_python X.Y -> an interpreter of that version (Debian's first, then PATH, then pyenv)
find_python() {
  local want="$1" cand
  for cand in "/usr/bin/python$want" "$(command -v "python$want" 2>/dev/null)" \
              "${PYENV_ROOT:-$HOME/.pyenv}"/versions/"$want".*/bin/python"$want"; do
    [ -n "$cand" ] && [ -x "$cand" ] || continue
    if [ "$("$cand" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)" = "$want" ]
    then echo "$cand"; return 0; fi
  done
  return 1
}

# The matrix of this machine: "debian" plus the bpy versions whose requirements file lists this
# Debian release (or lists it conditionally and its Python is installed).
matrix() {
  local rel req name py
  rel="$(debian_release)"
  echo debian
  for req in "$here"/requirements/bpy-*.txt; do
    name="$(basename "$req" .txt)"
    py="$(header "$req" python)"
    if [[ " $(header "$req" debian) " == *" $rel "* ]]; then
      echo "$name"
    elif [[ " $(header "$req" debian-if-python) " == *" $rel "* ]]; then
      if find_python "$py" > /dev/null; then echo "$name"
      else echo "[blender] $name: not in this machine's matrix (no Python $py)" >&2; fi
    fi
  done
}

# ensure_venv NAME -> path of a venv with the pinned bpy (created or reused); logs under $venvs
ensure_venv() {
  local name="$1" req="$here/requirements/$1.txt" dir="$venvs/$1" py
  [ -f "$req" ] || { echo "[blender] $name: no requirements file $req" >&2; return 1; }
  if [ -x "$dir/bin/python" ] && cmp -s "$req" "$dir/capscatter-requirements.txt"; then
    echo "$dir"; return 0
  fi
  py="$(header "$req" python)"
  local interp
  interp="$(find_python "$py")" || {
    echo "[blender] $name: needs Python $py, which this machine does not have" >&2; return 1; }
  echo "[blender] $name: creating $dir with $interp (pip log: $dir.log)" >&2
  rm -rf "$dir"
  mkdir -p "$venvs"
  if "$interp" -m venv "$dir" > "$dir.log" 2>&1 \
     && "$dir/bin/python" -m pip install --no-input -r "$req" >> "$dir.log" 2>&1; then
    cp "$req" "$dir/capscatter-requirements.txt"
    echo "$dir"; return 0
  fi
  echo "[blender] $name: installing $req failed; last lines of $dir.log:" >&2
  tail -n 15 "$dir.log" >&2
  rm -rf "$dir"
  return 1
}

run_debian() {
  local blender="${BLENDER:-blender}"
  command -v "$blender" > /dev/null || {
    echo "[blender] debian: '$blender' not found (Debian package blender)" >&2; return 1; }
  echo "[blender] debian: $("$blender" --version 2>/dev/null | head -n1)"
  BLENDER="$blender" "$blender" -b --factory-startup --python-exit-code 1 \
    -P "$here/run_pytest.py" -- "$@"
}

run_bpy() {
  local name="$1" dir tmp code
  shift
  dir="$(ensure_venv "$name")" || return 1
  echo "[blender] $name: bpy $("$dir/bin/python" -m pip show bpy 2>/dev/null \
    | sed -n 's/^Version: //p') on Python $("$dir/bin/python" -c 'import sys; print(sys.version.split()[0])');" \
    "windowed tests deselected (bpy has no window)"
  # An empty user folder per run: nothing of the machine's own Blender settings leaks in.
  tmp="$(mktemp -d)"
  BLENDER_USER_RESOURCES="$tmp/resources" BLENDER_USER_CONFIG="$tmp/config" \
  BLENDER_USER_SCRIPTS="$tmp/scripts" BLENDER_USER_EXTENSIONS="$tmp/extensions" \
  BLENDER_USER_DATAFILES="$tmp/datafiles" \
    "$dir/bin/python" "$here/run_pytest.py" -- -m "not windowed" "$@"
  code=$?
  rm -rf "$tmp"
  return $code
}

if [ "${1:-}" = "--list" ]; then matrix; exit 0; fi

blenders="${CAPSCATTER_BLENDERS:-$(matrix)}"
failed=()
passed=()
for b in $blenders; do
  echo "=== Blender: $b"
  case "$b" in
    debian) run_debian "$@" ;;
    bpy-*) run_bpy "$b" "$@" ;;
    *) echo "[blender] unknown Blender '$b' (debian or bpy-X.Y)" >&2; false ;;
  esac
  if [ $? -eq 0 ]; then passed+=("$b"); else failed+=("$b"); fi
done
echo "=== Blender matrix: passed: ${passed[*]:-none}; failed: ${failed[*]:-none}"
[ ${#failed[@]} -eq 0 ] && [ ${#passed[@]} -gt 0 ]
