#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for SECONDS (default 60),
# one after another. Exits non-zero if any target crashes, leaks, times out or runs out of
# memory; the input that did it is left in <build>/fuzz-work/<target>/artifacts/ — turn it
# into a regression test in tests/io/fuzz_regression_test.cpp.
#   fuzz/run-all.sh 60              POLYCHROME_FUZZ_BUILD=dir to build elsewhere
#   FUZZ_TARGETS="fuzz_ply" fuzz/run-all.sh 300
set -euo pipefail
seconds=${1:-60}
here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")
build=${POLYCHROME_FUZZ_BUILD:-$repo/build-fuzz}
targets=${FUZZ_TARGETS:-"fuzz_obj fuzz_ply fuzz_off fuzz_stl fuzz_gltf fuzz_scribbles"}

if [[ ! -f "$build/build.ninja" ]]; then
  CC=clang CXX=clang++ cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DPOLYCHROME_FUZZ=ON -DPOLYCHROME_SERVER=OFF -DPOLYCHROME_RENDER=OFF -DPOLYCHROME_TESTS=OFF \
    -DPOLYCHROME_BENCH=OFF >/dev/null
fi
# shellcheck disable=SC2086
ninja -C "$build" -j2 $targets

status=0
for t in $targets; do
  work="$build/fuzz-work/$t"
  mkdir -p "$work/corpus" "$work/artifacts"
  dict=()
  [[ -f "$here/dict/$t.dict" ]] && dict=(-dict="$here/dict/$t.dict")
  # New inputs go to the work corpus; the seeds in fuzz/corpus are only read.
  # A 4 KiB input must never need 256 MiB: -malloc_limit_mb catches unchecked counts.
  if "$build/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=1536 -malloc_limit_mb=256 \
       -max_len=4096 -print_final_stats=1 -artifact_prefix="$work/artifacts/" "${dict[@]}" \
       "$work/corpus" "$here/corpus/$t" >"$work/log" 2>&1; then
    echo "$t: ok ($(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log" | grep -o '[0-9]*$') runs in ${seconds}s)"
  else
    echo "$t: FAILED — see $work/log and $work/artifacts/"
    grep -m5 -E 'ERROR|runtime error|invariant|deadly|leak' "$work/log" || true
    status=1
  fi
done
exit $status
