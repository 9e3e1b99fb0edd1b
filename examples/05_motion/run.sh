#!/usr/bin/env bash
# Motion to motion: CMU 01_01 re-timed and re-composed to follow another take of the same subject
# (CMU 01_03, first 12 s). Any skeleton works as the control: only its own distances matter.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
MAMM=${MAMM:-$here/../../build/release/apps/mamm/mamm}
OUT=${OUT:-$here/out}
mkdir -p "$OUT"
"$MAMM" align --motion "$here/../../data/cmu_01_01_30fps.bvh" --control "$here/../../data/cmu_01_03_30fps_12s.bvh" \
  --out "$OUT/motion.bvh" --report "$OUT/motion_report.json"
"$MAMM" inspect "$OUT/motion.bvh"
