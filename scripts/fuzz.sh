#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang, MAMM_FUZZ=ON, ASan + UBSan) and runs them.
#
# What CI runs (scripts/test.sh), deterministic: the same inputs on every machine, every time:
#   scripts/fuzz.sh --ctest              the CTest cases (label "fuzz"), two per target: replay every
#                                        seed and regression input once, then a fixed number of
#                                        executions from a fixed -seed (fuzz/CMakeLists.txt); prints
#                                        the executions and seed of each target
# Open-ended fuzzing, to look for new findings (random seed; results vary from run to run):
#   scripts/fuzz.sh                      every target for 60 s, one after the other
#   scripts/fuzz.sh --seconds 300 sketch labels
#   scripts/fuzz.sh --runs 1000000 bvh   fuzz_bvh for one million executions
#
# MAMM_FUZZ_BUILD=DIR uses DIR as the build folder (default build/fuzz, the preset's). New inputs go
# to DIR/corpus/TARGET (the seeds in fuzz/corpus/TARGET and the inputs of fixed findings in
# fuzz/regressions/TARGET are only read), crash, leak, timeout and out-of-memory inputs to
# DIR/artifacts/TARGET-*, each log to DIR/logs/TARGET.log. Exits non-zero when any target failed.
# Reproduce an artifact with
#   DIR/fuzz/fuzz_TARGET DIR/artifacts/TARGET-crash-...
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
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang++ not found (bash scripts/install-deps.sh installs clang and libclang-rt-14-dev)" >&2
  exit 2
fi

build="${MAMM_FUZZ_BUILD:-build/fuzz}"
cmake --preset fuzz -B "$build" >/dev/null
cmake --build "$build" --target mamm_fuzz

if [[ $ctest_only -eq 1 ]]; then
  cmake --build "$build" --target mamm  # the always-on robustness tests run the CLI
  # Two cases at a time on CI's 2 cores: each runs a fixed number of executions, so -j changes
  # only the wall time, never what is run.
  status=0
  ctest --test-dir "$build" -L fuzz -j "$(nproc)" --output-on-failure || status=$?
  echo "fuzz cases (seed, executions; fuzz/CMakeLists.txt):"
  cat "$build"/fuzz/ctest/*/replay.summary "$build"/fuzz/ctest/*/run.summary 2>/dev/null | sed 's/^/  /'
  exit $status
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
