#!/usr/bin/env bash
# Checks the peak-memory estimate that `mamm align` prints (apps/mamm/memory_estimate.cpp) against
# the peak RSS that /usr/bin/time -v measures, on the bundled clip at several sizes, with glibc's
# default malloc and with MALLOC_MMAP_THRESHOLD_=131072 (freed matrices go back to the system at
# once). docs/robustness.md has the figures. Takes about 3 minutes on 2 cores.
#
#   scripts/measure-memory.sh [path/to/mamm]      (default build/ci/apps/mamm/mamm)
set -euo pipefail
cd "$(dirname "$0")/.."
mamm=${1:-build/ci/apps/mamm/mamm}
[[ -x $mamm ]] || { echo "measure-memory.sh: no $mamm (build first, or name the binary)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "measure-memory.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq 0 39); do echo $(((i % 10) - 5)); done >"$tmp/short.csv"  # 40 frames at the working rate
clip=data/cmu_01_01_30fps.bvh
chirp=data/wave_chirp.json

# peak RSS (MB) and the printed estimate (MB) of one run; MALLOC_MMAP_THRESHOLD_ from the caller.
measure() {
  local out
  out=$(/usr/bin/time -v "$mamm" align "$@" --out "$tmp/out.bvh" 2>&1) || { echo "failed: $*" >&2; echo "$out" >&2; exit 1; }
  frames=$(sed -n 's/^mamm align: \([0-9]*\) original frames x \([0-9]*\) control.*/\1 x \2/p' <<<"$out")
  est=$(sed -n 's/^mamm align: estimated peak memory \([0-9]*\) MB.*/\1/p' <<<"$out")
  rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' <<<"$out")
}

printf '%-10s %-13s %-5s %8s %11s %6s %11s %6s\n' case "Nx x Ny" sched estimate "RSS malloc" ratio "RSS mmap" ratio
row() {
  local name=$1 sched=fast
  shift
  [[ " $* " == *" exact "* ]] && sched=exact
  unset MALLOC_MMAP_THRESHOLD_
  measure "$@"
  local rss_default=$rss
  MALLOC_MMAP_THRESHOLD_=131072 measure "$@"
  awk -v n="$name" -v f="$frames" -v s="$sched" -v e="$est" -v a="$rss_default" -v b="$rss" 'BEGIN {
    printf "%-10s %-13s %-5s %5d MB %8.1f MB %6.2f %8.1f MB %6.2f\n", n, f, s, e, a / 1024, a / 1024 / e, b / 1024, b / 1024 / e }'
}
quick=(--stages 2 --rounds 2)  # the last stage is full length either way: the peak is the same
row demo      --motion $clip --control $chirp
row 60s       --motion $clip --control $chirp --seconds 60 "${quick[@]}"
row 60s-loop  --motion $clip --control $chirp --seconds 60 --loop "${quick[@]}"
row 5s-to-60s --motion $clip --control $chirp --range 0:5 --seconds 60 "${quick[@]}"
row short-90  --motion $clip --control "$tmp/short.csv" --fps 90 "${quick[@]}"
row 60fps     --motion $clip --control $chirp --fps 60 --seconds 25 "${quick[@]}"
row 90fps     --motion $clip --control $chirp --fps 90 --seconds 30 "${quick[@]}"
row 120fps    --motion $clip --control $chirp --fps 120 --seconds 40 "${quick[@]}"
row exact     --motion $clip --control $chirp --seconds 20 --schedule exact "${quick[@]}"
