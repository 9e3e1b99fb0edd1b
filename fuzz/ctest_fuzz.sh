#!/usr/bin/env bash
# One CTest fuzz case (declared in fuzz/CMakeLists.txt, label "fuzz"). Both modes are deterministic,
# so CI's result does not depend on luck or on the machine's speed:
#
#   ctest_fuzz.sh replay EXE WORK DIR... [-- FLAG...]
#       runs every file in DIR... once (the seeds and the inputs of fixed findings); each must pass
#   ctest_fuzz.sh run EXE WORK SEED RUNS DIR... [-- FLAG...]
#       fuzzes for exactly RUNS executions from libFuzzer's -seed=SEED, starting from the inputs in
#       DIR...; new inputs go to WORK/corpus, emptied first (so every run starts from the same
#       corpus and nothing is written beside the seeds), findings to WORK/artifacts/
#
# FLAGs go to libFuzzer as they are (-timeout, -rss_limit_mb, -dict, ...). libFuzzer's output goes
# to WORK/MODE.log, printed in full when the case fails; one summary line (executions, seed, time)
# is printed and written to WORK/MODE.summary, which `scripts/fuzz.sh --ctest` shows as a table.
set -uo pipefail

mode="$1"; exe="$2"; work="$3"; shift 3
seed=""; runs=""
if [[ $mode == run ]]; then seed="$1"; runs="$2"; shift 2; fi
dirs=(); flags=()
while [[ $# -gt 0 && $1 != -- ]]; do dirs+=("$1"); shift; done
[[ $# -gt 0 ]] && shift
flags=("$@")

target="${exe##*/}"
mkdir -p "$work/artifacts"
log="$work/$mode.log"
summary="$work/$mode.summary"
rm -f "$summary"
flags+=("-artifact_prefix=$work/artifacts/")

start=$(date +%s.%N)
if [[ $mode == replay ]]; then
  mapfile -t inputs < <(find "${dirs[@]}" -type f | LC_ALL=C sort)
  if [[ ${#inputs[@]} -eq 0 ]]; then
    echo "$target: no inputs in ${dirs[*]}" >&2
    exit 1
  fi
  "$exe" "${flags[@]}" "${inputs[@]}" >"$log" 2>&1
  status=$?
  passed=$(grep -c '^Executed ' "$log")
  what="replayed $passed of ${#inputs[@]} inputs (${dirs[*]##*/fuzz/})"
elif [[ $mode == run ]]; then
  rm -rf "$work/corpus"
  mkdir -p "$work/corpus"
  # Without address randomisation (setarch -R) where the system allows it: the coverage features
  # include the stack depth, which shifted with a randomised stack and made two runs from the same
  # seed part after about 100,000 executions (fuzz_wave, fuzz_studio_request, fuzz_audio).
  norandom=()
  if setarch -R true 2>/dev/null; then norandom=(setarch -R); fi
  # -reload=0: never re-read the corpus folder on a timer (the only time-dependent input).
  "${norandom[@]}" "$exe" "-seed=$seed" "-runs=$runs" -reload=0 -print_final_stats=1 "${flags[@]}" "$work/corpus" \
    "${dirs[@]}" >"$log" 2>&1
  status=$?
  done_runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]* corp: [0-9]*/[^ ]*' "$log" | tail -1)
  what="${done_runs:-?} executions (-runs=$runs) from -seed=$seed${norandom[*]:+ (setarch -R)}; final $cov"
else
  echo "ctest_fuzz.sh: unknown mode '$mode' (replay or run)" >&2
  exit 2
fi
end=$(date +%s.%N)
secs=$(awk -v a="$start" -v b="$end" 'BEGIN{printf "%.1f", b-a}')

if [[ $status -eq 0 ]]; then
  line="$target $mode: $what; ${secs} s; ok"
else
  line="$target $mode: $what; ${secs} s; FAILED (exit $status, log $log)"
  cat "$log"
  echo "reproduce: $exe $work/artifacts/<file>  (the input that failed is in $work/artifacts/)"
fi
echo "$line"
echo "$line" >"$summary"
exit $status
