#!/usr/bin/env bash
# Waveform (the paper's Fig. 6): a sine whose frequency steps from 0.4 Hz to 1.2 Hz, then a sine
# whose centre alternates. The hops follow the period; the alternating centre selects poses.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
MAMM=${MAMM:-$here/../../build/release/apps/mamm/mamm}
OUT=${OUT:-$here/out}
mkdir -p "$OUT"
"$MAMM" make-control wave --freq 0.4,1.2 --seconds 10 --out "$OUT/wave_steps.json"
"$MAMM" align --motion "$here/../../data/cmu_01_01_30fps.bvh" --range 0:8 --control "$OUT/wave_steps.json" \
  --out "$OUT/wave_steps.bvh" --report "$OUT/wave_steps_report.json"
"$MAMM" make-control wave --freq 0.8 --center-alternate 1 --center-period 2.5 --seconds 10 --out "$OUT/wave_centre.json"
"$MAMM" align --motion "$here/../../data/cmu_01_01_30fps.bvh" --range 0:8 --control "$OUT/wave_centre.json" \
  --out "$OUT/wave_centre.bvh" --report "$OUT/wave_centre_report.json"
"$MAMM" inspect "$OUT/wave_steps.bvh"
