#!/usr/bin/env bash
# Copies into DEST every shared library that LIB needs beyond glibc, libstdc++ and libgcc_s
# (for libcapscatter.so: TBB and GMP), each under its soname, with the Debian copyright file of
# its package and the licence texts that file refers to (DEST/licenses/). LIB carries RUNPATH
# $ORIGIN, so it finds them beside itself on a machine that lacks them.
#   addon/bundle_runtime.sh LIB DEST
# The sonames that stay with the system: addon/system_libs.txt (the tests check against it).
set -euo pipefail
lib="$1"
dest="$2"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mapfile -t system < <(grep -v '^\s*#' "$here/system_libs.txt" | grep -v '^\s*$')
mkdir -p "$dest/licenses"

is_system() {
  local s
  for s in "${system[@]}"; do [ "$s" = "$1" ] && return 0; done
  return 1
}

copy_licence() {  # copy_licence FILE: the copyright file of the package that owns FILE
  local pkg doc
  pkg="$(dpkg -S "$(readlink -f "$1")" 2>/dev/null | head -n1 | cut -d: -f1)" || true
  [ -n "$pkg" ] || { echo "bundle_runtime: no Debian package owns $1" >&2; exit 1; }
  doc="/usr/share/doc/$pkg/copyright"
  [ -f "$doc" ] || { echo "bundle_runtime: $doc missing" >&2; exit 1; }
  cp "$doc" "$dest/licenses/$pkg.copyright"
  grep -o '/usr/share/common-licenses/[A-Za-z0-9.+_-]*' "$doc" | sed 's/[.]$//' | sort -u \
    | while read -r text; do [ -f "$text" ] && cp "$text" "$dest/licenses/"; done
}

# ldd lists the whole closure (the bundled libraries' own needs included).
ldd "$lib" | awk '$2 == "=>" && $3 ~ /^\// { print $1, $3 }' | while read -r soname path; do
  is_system "$soname" && continue
  cp "$(readlink -f "$path")" "$dest/$soname.tmp"
  mv "$dest/$soname.tmp" "$dest/$soname"
  copy_licence "$path"
done
