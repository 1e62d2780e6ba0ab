#!/usr/bin/env bash
# pipelines/fuzz/run.sh SECONDS [TARGET...]: fuzzes each reader for SECONDS with libFuzzer, AddressSanitizer
# and UndefinedBehaviorSanitizer (default: every target, one after the other).
# Builds build-fuzz/ with clang (VOLMESH_FUZZ=ON). Each target starts from the committed corpus
# (pipelines/fuzz/corpus/TARGET) and keeps what it finds in build-fuzz/corpus/TARGET; a crash, a leak, a
# hang over 10 s or more than 2 GB is saved in build-fuzz/findings/TARGET/ and fails the run (exit 1).
# Prints one line per target: executions, executions per second, corpus size, findings.
# Add an interesting input to the committed corpus with libFuzzer's -merge=1 (see the README).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
seconds=${1:-}
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: pipelines/fuzz/run.sh SECONDS [TARGET...]" >&2
  exit 64
fi
shift
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(nrrd seg nifti metaimage inr dicom vdb msh vtu medit manifest tissues)

build=$root/build-fuzz
export CCACHE_BASEDIR=$root
# A new build leaves the tests out (fewer units to compile); one configured with -DVOLMESH_TESTS=ON keeps
# them, and then runs the whole suite under the same sanitizers (ctest in build-fuzz/).
tests=()
[ -f "$build/CMakeCache.txt" ] || tests=(-DVOLMESH_TESTS=OFF)
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DVOLMESH_FUZZ=ON "${tests[@]}" >/dev/null
cmake --build "$build" -j "$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}")

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=suppressions=$root/pipelines/fuzz/lsan.supp
failed=0
for t in "${targets[@]}"; do
  corpus=$build/corpus/$t findings=$build/findings/$t log=$build/fuzz-$t.log
  mkdir -p "$corpus" "$findings"
  # Only this run's findings count: those of an earlier run stay, for reading, but do not fail this one.
  stamp=$build/findings/.start-$t
  touch "$stamp"
  status=0
  asan=$ASAN_OPTIONS
  # VTK has no frame pointers: the suppression of its reader's leak (lsan.supp) needs full stacks.
  [ "$t" = vtu ] && asan=$asan:fast_unwind_on_malloc=0
  # stdout closed: the readers' libraries print there; sanitizer and libFuzzer reports go to stderr (the log).
  ASAN_OPTIONS=$asan "$build/bin/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -close_fd_mask=1 -print_final_stats=1 \
    -artifact_prefix="$findings/" "$corpus" "$root/pipelines/fuzz/corpus/$t" >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  found=$(find "$findings" -type f -newer "$stamp" | wc -l)
  echo "$t: ${runs:-?} executions, ${speed:-?}/s, corpus $(find "$corpus" -type f | wc -l) files, findings $found (exit $status; log $log)"
  if [ "$status" -ne 0 ] || [ "$found" -ne 0 ]; then failed=1; fi
done
exit $failed
