#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang, MAMM_FUZZ=ON, ASan + UBSan) and runs each
# one in turn on its seed corpus, one at a time.
#
#   scripts/fuzz.sh                      every target for 60 s
#   scripts/fuzz.sh --runs 1000000 bvh   fuzz_bvh for one million executions
#   scripts/fuzz.sh --seconds 300 sketch labels
#   scripts/fuzz.sh --ctest              the bounded CTest runs (label "fuzz") that CI uses
#
# New inputs go to build/fuzz/corpus/TARGET (the seeds in fuzz/corpus/TARGET and the inputs of fixed
# findings in fuzz/regressions/TARGET are only read), crash,
# leak, timeout and out-of-memory inputs to build/fuzz/artifacts/TARGET-*, each log to
# build/fuzz/logs/TARGET.log. Exits non-zero when any target failed. Reproduce an artifact with
#   build/fuzz/fuzz/fuzz_TARGET build/fuzz/artifacts/TARGET-crash-...
set -euo pipefail
cd "$(dirname "$0")/.."

mode=seconds
amount=60
ctest_only=0
targets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --runs) mode=runs; amount="$2"; shift 2 ;;
    --seconds) mode=seconds; amount="$2"; shift 2 ;;
    --ctest) ctest_only=1; shift ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang++ not found (bash scripts/install-deps.sh installs clang and libclang-rt-14-dev)" >&2
  exit 2
fi

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target mamm_fuzz
build=build/fuzz

if [[ $ctest_only -eq 1 ]]; then
  cmake --build --preset fuzz --target mamm  # the always-on robustness tests run the CLI
  exec ctest --preset fuzz -L fuzz -j "$(nproc)"  # one core per target: each runs for a fixed time
fi

if [[ ${#targets[@]} -eq 0 ]]; then
  for exe in "$build"/fuzz/fuzz_*; do
    [[ -x "$exe" ]] && targets+=("${exe##*/fuzz_}")
  done
fi

mkdir -p "$build/artifacts" "$build/logs"
status=0
printf '%-15s %12s %10s %8s  %s\n' target executions exec/s seconds result
for t in "${targets[@]}"; do
  exe="$build/fuzz/fuzz_$t"
  if [[ ! -x "$exe" ]]; then
    echo "fuzz.sh: no target fuzz_$t (built: $(ls "$build/fuzz" | grep '^fuzz_' | tr '\n' ' '))" >&2
    exit 2
  fi
  mkdir -p "$build/corpus/$t"
  args=(-timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "-artifact_prefix=$build/artifacts/$t-")
  [[ -f "fuzz/dict/$t.dict" ]] && args+=("-dict=fuzz/dict/$t.dict")
  if [[ $mode == runs ]]; then args+=("-runs=$amount"); else args+=("-max_total_time=$amount"); fi
  log="$build/logs/$t.log"
  start=$(date +%s.%N)
  dirs=("$build/corpus/$t" "fuzz/corpus/$t")
  [[ -d "fuzz/regressions/$t" ]] && dirs+=("fuzz/regressions/$t")
  if "$exe" "${args[@]}" "${dirs[@]}" >"$log" 2>&1; then
    result=ok
  else
    result="FAILED (see $log)"
    status=1
  fi
  end=$(date +%s.%N)
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  printf '%-15s %12s %10s %8.0f  %s\n' "$t" "${runs:-?}" "${rate:-?}" "$(awk -v a="$start" -v b="$end" 'BEGIN{print b-a}')" "$result"
done
exit $status
