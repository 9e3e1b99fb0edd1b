#!/usr/bin/env bash
# Audio: the CC0 percussion loop bundled in data/ (Sonic Pi's loop_compus, 6.5 s) as 40 MFCC per
# frame at 30 fps; the hops are re-timed to the music's structure.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
MAMM=${MAMM:-$here/../../build/release/apps/mamm/mamm}
OUT=${OUT:-$here/out}
mkdir -p "$OUT"
"$MAMM" control "$here/../../data/loop_compus.flac" --out "$OUT/mfcc.csv" --plot "$OUT/mfcc.png"
"$MAMM" align --motion "$here/../../data/cmu_01_01_30fps.bvh" --range 0:8 --control "$here/../../data/loop_compus.flac" \
  --standardize --out "$OUT/audio.bvh" --report "$OUT/audio_report.json" --plots "$OUT/audio_plots"
"$MAMM" inspect "$OUT/audio.bvh"
