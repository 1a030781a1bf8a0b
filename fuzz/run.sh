#!/usr/bin/env bash
# Runs the libFuzzer targets for a bounded time each (not part of CI; docs/RELIABILITY.md):
#   fuzz/run.sh [SECONDS_PER_TARGET] [TARGET ...]      (default 300 s, all four targets)
#   FUZZ_RUNS=1000000 fuzz/run.sh 900                   (each until 1e6 executions, at most 900 s)
#   FUZZ_KEEP_GOING=1 fuzz/run.sh 3600 fuzz_checkpoint  (libFuzzer's fork mode: a crash, leak, hang
#                                                       or OOM is saved and the run goes on)
# FUZZ_NICE=15 runs at another niceness (default 10).
# FUZZ_RESEAL=1 fuzz/run.sh 600 fuzz_checkpoint: the checkpoint target's resealed mode (every input
#   sealed before it is read, so mutations of the HDF5 contents reach libhdf5; fuzz_checkpoint.cpp),
#   seeded with the two seed checkpoints only, in its own working corpus, never merged into the
#   committed one (libhdf5's known faults on damaged metadata are reachable there).
# Builds build-fuzz/ with clang-14 (-DTHIXODEM_FUZZ=ON: ASan + UBSan + libFuzzer), runs each
# target niced on its working corpus (build-fuzz/corpus/TARGET, seeded with the committed
# fuzz/corpus/TARGET), stops at the first crash, leak, sanitizer report or 10 s hang (the input
# lands in build-fuzz/artifacts/), prints the executions, and merges what added coverage into
# fuzz/corpus/TARGET (commit it: the suite replays that corpus in every build).
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-300}
[[ $# -gt 0 ]] && shift
targets=("$@")
[[ ${#targets[@]} -eq 0 ]] && targets=(fuzz_kinetics_scenario fuzz_dem_scene fuzz_coupled_scene fuzz_checkpoint)
jobs=${FUZZ_BUILD_JOBS:-2}
niceness=${FUZZ_NICE:-10}
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_CXX_COMPILER=clang++-14 -DTHIXODEM_FUZZ=ON -DBUILD_TESTING=OFF -DTHIXODEM_NATIVE=OFF >/dev/null
nice -n "$niceness" cmake --build build-fuzz -j"$jobs" --target "${targets[@]}"
mkdir -p build-fuzz/artifacts
# an allocation of more than 2 GiB fails as it does under the checkpoint reader's address-space
# cap in a build without ASan (io/dem_checkpoint.cpp, ReadMemoryCap), not as an ASan abort
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=1:max_allocation_size_mb=2048}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0}
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
keep_going=()
[[ -n ${FUZZ_KEEP_GOING:-} ]] && keep_going=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
status=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t
  seeds=fuzz/corpus/$t
  if [[ -n ${FUZZ_RESEAL:-} && $t == fuzz_checkpoint ]]; then
    export THIXODEM_FUZZ_RESEAL=1
    work=build-fuzz/corpus/$t-resealed
    seeds=build-fuzz/seeds-resealed
    mkdir -p "$seeds"
    cp fuzz/corpus/$t/seed-*.h5 "$seeds"/
  fi
  mkdir -p "$work"
  echo "== $t: ${secs} s"
  if ! nice -n "$niceness" "build-fuzz/fuzz/$t" "$work" "$seeds" -max_total_time="$secs" -runs="${FUZZ_RUNS:--1}" -timeout=10 "${keep_going[@]}" \
      -rss_limit_mb=2048 -malloc_limit_mb=4096 -max_len="$([[ $t == fuzz_checkpoint ]] && echo 262144 || echo 65536)" -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$t-" \
      >"build-fuzz/$t.log" 2>&1; then
    echo "$t: FINDING (build-fuzz/$t.log, build-fuzz/artifacts/$t-*)"
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "build-fuzz/$t.log" || grep -E "^#[0-9]+: " "build-fuzz/$t.log" | tail -1 || true
  [[ -n ${THIXODEM_FUZZ_RESEAL:-} ]] && { unset THIXODEM_FUZZ_RESEAL; continue; }
  nice -n "$niceness" "build-fuzz/fuzz/$t" -merge=1 "fuzz/corpus/$t" "$work" >/dev/null 2>&1 || true
done
exit $status
