#!/usr/bin/env bash
# Hostile-input checks, run by scripts/test.sh (or alone):
#   1. a sanitizer build (clang, AddressSanitizer + UndefinedBehaviorSanitizer, -O1) of the
#      library, the CLI, the native test suite and the fuzz targets, in $CAPSCATTER_BUILD/sanitize;
#   2. the native test suite (ctest) in that build;
#   3. every fuzz target (libFuzzer) for a bounded time, seeded with tests/corpus/<target>/.
# Any sanitizer report, crash, leak, timeout or oversized allocation fails the run.
# CAPSCATTER_FUZZ_SECONDS (default 8) is each reader target's time; the C ABI target gets 4x.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CAPSCATTER_BUILD:-$root/build}/sanitize"
seconds="${CAPSCATTER_FUZZ_SECONDS:-8}"
echo "=== hostile input: sanitizer build, native tests under ASan + UBSan, fuzz targets"
for tool in clang clang++; do
  command -v "$tool" > /dev/null || { echo "[hostile] $tool missing (scripts/debian-packages.txt)"; exit 1; }
done

flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined"
flags="$flags -fsanitize=fuzzer-no-link"
mkdir -p "$build"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" -DCAPSCATTER_SANITIZE_BUILD=ON \
  -DCAPSCATTER_SKIP_SOURCES= > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
nice cmake --build "$build" -j"$(nproc)" > "$build/build.log" 2>&1 || { tail -50 "$build/build.log"; exit 1; }

# The tests link the static core and the shared library (which embeds it): the same globals
# twice, by design, so ASan's ODR check is off; everything else is on and fatal.
export ASAN_OPTIONS="detect_odr_violation=0:detect_leaks=1:abort_on_error=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
echo "=== native tests under ASan + UBSan ($build)"
(cd "$build" && ctest --output-on-failure -j2) || status=1

echo "=== fuzz targets (${seconds}s per reader, $((4 * seconds))s for the C ABI)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for target in off obj ply stl points xyz capi; do
  t="$seconds"
  [ "$target" = capi ] && t=$((4 * seconds))
  mkdir -p "$work/$target"
  # New inputs go to the scratch folder (first); the committed seeds are only read.
  if "$build/bin/fuzz_$target" -seed=1 -artifact_prefix="$build/findings-$target-" -max_total_time="$t" -timeout=10 -rss_limit_mb=2048 \
       -malloc_limit_mb=64 -max_len=4096 -print_final_stats=0 \
       "$work/$target" "$root/tests/corpus/fuzz_$target" > "$work/$target.log" 2>&1; then
    echo "fuzz_$target: $(grep -Eo 'Done [0-9]+ runs in [0-9]+ second.*' "$work/$target.log" | tail -1)"
  else
    echo "fuzz_$target: FINDING"; tail -40 "$work/$target.log"; status=1
  fi
done
exit $status
