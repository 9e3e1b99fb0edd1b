#!/usr/bin/env bash
# mamm align and the library schedule (docs/libraries.md, "The library schedule"): above
# kLibraryAutoFrames (12000) frames the fast schedule switches by itself and says so, with an
# estimate that covers the selection, not the dense schedule's L_X^2; --schedule exact never
# switches; --schedule library on a small library keeps part of it, reports it on stderr and in the
# report (schedule, library_schedule), and writes a valid BVH of the control's length.
# usage: library_schedule_cli.sh MAMM REPO_DIR WORK_DIR
set -u
MAMM=$1
REPO=$(cd "$2" && pwd)
W=$3
rm -rf "$W" && mkdir -p "$W/big" "$W/small"
CLIP=$REPO/data/cmu_01_01_30fps.bvh  # 688 frames at 30 fps (trimmed to 687 or so)
for i in $(seq -w 1 18); do ln -s "$CLIP" "$W/big/take_$i.bvh"; done
cp "$CLIP" "$REPO/data/cmu_01_03_30fps_12s.bvh" "$W/small/"
CONTROL=$REPO/data/wave_chirp.json
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
has() { grep -qF -- "$2" "$W/$1.err" || fail "$1: stderr lacks '$2': $(cat "$W/$1.err")"; }

# 1. 18 takes (over 12,000 frames): the fast schedule switches, and the estimate is the library
#    schedule's (hundreds of MB; the dense one would be over 5 GB). --max-memory 1 stops before
#    the alignment.
"$MAMM" align --motion "$W/big" --control "$CONTROL" --out "$W/big.bvh" --cache off --max-memory 1 \
  >/dev/null 2>"$W/auto.err"
[ $? -eq 1 ] || fail "auto: expected exit 1 (--max-memory 1): $(cat "$W/auto.err")"
has auto "original frames: above 12000 the fast schedule switches to the library schedule (4000 frames kept; --schedule exact stays dense)"
need=$(sed -n 's/.*the alignment needs about \([0-9]*\) MB.*/\1/p' "$W/auto.err")
[ -n "$need" ] && [ "$need" -gt 20 ] && [ "$need" -lt 2000 ] ||
  fail "auto: the estimate is not the library schedule's: '$need' MB: $(cat "$W/auto.err")"
[ -e "$W/big.bvh" ] && fail "auto: wrote an output past --max-memory"

# 2. --schedule exact does not switch: no such line, and the dense estimate (far larger).
"$MAMM" align --motion "$W/big" --control "$CONTROL" --out "$W/big.bvh" --cache off --max-memory 1 \
  --schedule exact >/dev/null 2>"$W/exact.err"
grep -qF "switches to the library schedule" "$W/exact.err" && fail "exact: switched: $(cat "$W/exact.err")"
dense=$(sed -n 's/.*the alignment needs about \([0-9]*\) MB.*/\1/p' "$W/exact.err")
[ -n "$dense" ] && [ "$dense" -gt 5000 ] || fail "exact: expected a dense estimate over 5000 MB, got '$dense'"

# 3. --schedule library on two takes (1,047 frames) with a budget of 400: part of the library is
#    kept, stderr and the report say so, the output has the control's 300 frames.
"$MAMM" align --motion "$W/small" --control "$CONTROL" --out "$W/small.bvh" --report "$W/small.json" \
  --cache off --schedule library --library-budget 400 --stages 2 --rounds 2 >"$W/small.out" 2>"$W/small.err" ||
  fail "small: $(cat "$W/small.err")"
has small "mamm align: library schedule: kept "
grep -qF "wrote $W/small.bvh: 300 frames at 30 fps" "$W/small.out" || fail "small: stdout: $(cat "$W/small.out")"
python3 - "$W/small.json" <<'PY' || fail "small: the report"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["schedule"] == "library", r["schedule"]
assert r["options"]["schedule"] == "library" and r["options"]["library_budget"] == 400
l = r["library_schedule"]
assert not l["automatic"] and 400 <= l["frames"] < 700 and l["library_frames"] > 1000, l
assert l["candidates"] > 0 and l["clusters"] > 0 and l["segments"] >= 1, l
p = r["provenance"]
assert len(p["clip"]) == 300 and abs(sum(p["share"]) - 1) < 1e-9
for c, f in zip(p["clip"], p["frame"]):
    assert 0 <= f < r["inputs"]["clips"][c]["frames_used"], (c, f)
PY
head -c 9 "$W/small.bvh" | grep -q HIERARCHY || fail "small: not a BVH"

# 4. A bad budget is a usage error naming the option.
"$MAMM" align --motion "$W/small" --control "$CONTROL" --out "$W/bad.bvh" --library-budget 10 \
  >/dev/null 2>"$W/bad.err"
[ $? -eq 2 ] || fail "bad budget: expected exit 2: $(cat "$W/bad.err")"
has bad "--library-budget"

[ $fails -eq 0 ] && echo "library schedule CLI: all passed"
exit $fails
