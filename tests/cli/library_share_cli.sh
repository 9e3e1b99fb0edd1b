#!/usr/bin/env bash
# mamm align's share-by-clip line on a library of more clips than it lists: the 12 copies of a
# take, the largest shares first, at most 8 named, then what the other clips supplied in all and
# how many supplied nothing; every figure is the report's provenance.share rounded.
# usage: library_share_cli.sh MAMM REPO_DIR WORK_DIR
set -u
MAMM=$1
REPO=$2
W=$3
rm -rf "$W" && mkdir -p "$W/lib"
for i in 01 02 03 04 05 06 07 08 09 10 11 12; do
  cp "$REPO/data/cmu_01_03_30fps_12s.bvh" "$W/lib/take_$i.bvh"
done
"$MAMM" align --motion "$W/lib" --control "$REPO/data/wave_chirp.json" --out "$W/out.bvh" \
  --report "$W/report.json" --cache off --stages 2 --rounds 2 >/dev/null 2>"$W/err" ||
  { echo "FAIL: mamm align exited $?: $(cat "$W/err")"; exit 1; }
line=$(grep '^mamm align: share of the output by clip: ' "$W/err")
[ -n "$line" ] || { echo "FAIL: no share line: $(cat "$W/err")"; exit 1; }
/usr/bin/python3 - "$line" "$W/report.json" "$W/lib" <<'PY'
import json, sys
line, report, lib = sys.argv[1], sys.argv[2], sys.argv[3]
share = json.load(open(report))["provenance"]["share"]
assert len(share) == 12, share
body = line.split("share of the output by clip: ", 1)[1]
parts = body.split("; ")
named = [p.rsplit(" ", 1) for p in parts[0].split(", ")]
# The largest shares, in order, at most 8 (a stable sort: ties keep the clips' order).
order = sorted(range(12), key=lambda c: -share[c])
used = [c for c in order if share[c] > 0]
expect = [("%s/take_%02d.bvh" % (lib, c + 1), share[c]) for c in used[:8]]
assert len(named) == len(expect), (named, expect)
for (name, value), (ename, evalue) in zip(named, expect):
    assert name == ename, (name, ename)
    assert abs(float(value) - round(evalue, 3)) < 1e-9, (name, value, evalue)
rest = parts[1:]
more = len(used) - len(expect)
unused = 12 - len(used)
want = []
if more:
    want.append("%d more clip%s " % (more, "" if more == 1 else "s"))
if unused:
    want.append("%d clip%s not used" % (unused, "" if unused == 1 else "s"))
assert len(rest) == len(want), (rest, want)
for got, w in zip(rest, want):
    assert got.startswith(w), (got, w)
if more:
    total = float(rest[0].split()[3])
    assert abs(total - round(sum(share[c] for c in used[8:]), 3)) < 1e-9, rest[0]
assert abs(sum(share) - 1) < 1e-9, sum(share)
print("share line: %d named, %d more, %d not used: checks passed" % (len(named), more, unused))
PY
