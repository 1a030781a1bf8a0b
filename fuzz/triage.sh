#!/usr/bin/env bash
# Runs every input the fuzzers saved (build-fuzz/artifacts/) again alone and prints one line per
# input: the sanitizer's verdict and the first frames past its interceptors, so that a campaign's
# findings can be sorted into ours and the libraries' (docs/RELIABILITY.md):
#   fuzz/triage.sh [ARTIFACT ...]                 (default: every file in build-fuzz/artifacts/)
#   FUZZ_RESEAL=1 fuzz/triage.sh                  (the checkpoint target's resealed mode)
set -uo pipefail
cd "$(dirname "$0")/.."
files=("$@")
[[ ${#files[@]} -eq 0 ]] && files=(build-fuzz/artifacts/*)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1:max_allocation_size_mb=2048}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0}
export OMP_NUM_THREADS=1
[[ -n ${FUZZ_RESEAL:-} ]] && export THIXODEM_FUZZ_RESEAL=1
for a in "${files[@]}"; do
  name=$(basename "$a")
  target=${name%%-crash-*}; target=${target%%-oom-*}; target=${target%%-timeout-*}; target=${target%%-leak-*}
  [[ -x build-fuzz/fuzz/$target ]] || { echo "$name | no fuzzer build-fuzz/fuzz/$target"; continue; }
  out=$(timeout 120 "build-fuzz/fuzz/$target" -rss_limit_mb=2048 -malloc_limit_mb=4096 "$a" 2>&1)
  verdict=$(echo "$out" | grep -m1 -oE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer): [A-Za-z-]+|runtime error: [^(]*" || true)
  frames=$(echo "$out" | grep -E "^ +#[0-9]+ " | grep -v -E "__interceptor|__asan|__sanitizer|fuzzer::|libc\.so|memmove-vec" |
           head -2 | sed -E 's/^ +#[0-9]+ 0x[0-9a-f]+ in //; s/^ +#[0-9]+ 0x[0-9a-f]+ +//; s/ \(BuildId[^)]*\)//; s#/lib/x86_64-linux-gnu/##' |
           cut -c1-90 | paste -sd ';' -)
  echo "$name | ${verdict:-no report when run alone} | $frames"
done
