#!/usr/bin/env bash
# Labels: segments hop/turn/hop/turn; frames under one label come from one kind of action.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
MAMM=${MAMM:-$here/../../build/release/apps/mamm/mamm}
OUT=${OUT:-$here/out}
mkdir -p "$OUT"
"$MAMM" align --motion "$here/../../data/cmu_01_01_30fps.bvh" --range 0:14 --control "$here/labels.txt" \
  --out "$OUT/labels.bvh" --report "$OUT/labels_report.json"
"$MAMM" inspect "$OUT/labels.bvh"
