#!/usr/bin/env bash
# Sketch: a circle drawn twice, the second time half as fast (timestamps in the file). The hops of
# CMU 01_01 follow its within-curve distances: the output repeats with the curve, slower on the
# second lap.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
MAMM=${MAMM:-$here/../../build/release/apps/mamm/mamm}
OUT=${OUT:-$here/out}
mkdir -p "$OUT"
"$MAMM" control "$here/circle_twice.json" --out "$OUT/sketch_control.csv" --plot "$OUT/sketch_control.png"
"$MAMM" align --motion "$here/../../data/cmu_01_01_30fps.bvh" --range 0:8 --control "$here/circle_twice.json" \
  --out "$OUT/sketch.bvh" --report "$OUT/sketch_report.json" --plots "$OUT/sketch_plots"
"$MAMM" inspect "$OUT/sketch.bvh"
