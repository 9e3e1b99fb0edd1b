#!/usr/bin/env bash
# mamm stream end to end: control piped in while it runs, BVH frame lines out as they are final,
# --out readable by io::read_bvh (mamm inspect), bad input exits 1 with the line and no --out.
# usage: stream_cli.sh MAMM REPO_DIR WORK_DIR
set -u
MAMM=$1
MOTION=$2/data/cmu_01_01_30fps.bvh
W=$3
rm -rf "$W" && mkdir -p "$W"
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
frame_lines() { awk 'f {n++} /^Frame Time:/ {f=1} END {print n+0}' "$1"; }
sine() { awk -v n="$1" -v p="$2" 'BEGIN {for (t = 0; t < n; t++) printf "%.9g\n", sin(6.283185307179586 * t / p)}'; }

# 1. Frames leave while the control is still arriving: 100 rows in, wait for frame lines, then
#    the rest. A fifo keeps the input open between the two parts.
mkfifo "$W/in"
"$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock off --out "$W/wave.bvh" <"$W/in" >"$W/wave_stdout.bvh" 2>"$W/wave.err" &
pid=$!
exec 3>"$W/in"
sine 200 40 | head -n 100 >&3
seen=0
for _ in $(seq 1 300); do
  seen=$(frame_lines "$W/wave_stdout.bvh")
  [ "$seen" -ge 70 ] && break
  sleep 0.1
done
# 100 rows in, lookahead 15 frames: at least 100 - 15 frames are final before the input ends.
[ "$seen" -ge 85 ] || fail "only $seen frame lines before the input ended (expected >= 85)"
grep -q '^Frames: 0$' "$W/wave_stdout.bvh" || fail "stdout has no 'Frames: 0' line"
sine 200 40 | tail -n 100 >&3
exec 3>&-
wait $pid || fail "wave stream exited $?: $(cat "$W/wave.err")"
[ "$(frame_lines "$W/wave_stdout.bvh")" = 200 ] || fail "stdout has $(frame_lines "$W/wave_stdout.bvh") frame lines, expected 200"
"$MAMM" inspect "$W/wave.bvh" >"$W/inspect.txt" || fail "--out is not readable: $(cat "$W/inspect.txt")"
grep -q '^frames      200 at 30 fps' "$W/inspect.txt" || fail "--out: $(grep frames "$W/inspect.txt")"
cmp -s <(sed '1,/^Frame Time:/d' "$W/wave_stdout.bvh") <(sed '1,/^Frame Time:/d' "$W/wave.bvh") ||
  fail "the frame lines on stdout differ from --out's"
grep -q 'mamm stream: 200 frames at 30 fps, lookahead 15 frames (0.5 s)' "$W/wave.err" || fail "summary: $(cat "$W/wave.err")"

# 1b. The default locks the feet: the streamed lines frame by frame (causally), --out over the
#     whole take. Both differ from the unlocked lines, with the same frame count, less foot skate
#     than unlocked and no pop or flip; a bad --foot-lock value is a usage error.
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --out "$W/locked.bvh" >"$W/locked_stdout.bvh" 2>"$W/locked.err" ||
  fail "locked stream exited $?: $(cat "$W/locked.err")"
cmp -s "$W/locked_stdout.bvh" "$W/wave_stdout.bvh" && fail "the streamed lines are not locked"
[ "$(frame_lines "$W/locked_stdout.bvh")" = 200 ] || fail "locked stdout has $(frame_lines "$W/locked_stdout.bvh") frame lines"
cmp -s <(sed '1,/^Frame Time:/d' "$W/locked.bvh") <(sed '1,/^Frame Time:/d' "$W/wave.bvh") &&
  fail "--out with the foot lock is the streamed lines unchanged"
[ "$(frame_lines "$W/locked.bvh")" = 200 ] || fail "locked --out has $(frame_lines "$W/locked.bvh") frame lines"
summary=$(grep -o 'feet locked: foot skate [0-9.]*x the original.s, [0-9.]*x unlocked; pops 0, flips 0; the streamed lines, locked as they went: [0-9.]*x, pops 0, flips 0' "$W/locked.err")
[ -n "$summary" ] || fail "locked summary: $(cat "$W/locked.err")"
locked=$(echo "$summary" | awk '{print $5}' | tr -d x)
unlocked=$(echo "$summary" | awk '{print $8}' | tr -d x)
live=$(echo "$summary" | awk '{print $21}' | tr -d x,)
awk -v a="$locked" -v b="$unlocked" 'BEGIN {exit !(a < b)}' || fail "foot skate locked ${locked}x, not below the unlocked ${unlocked}x"
awk -v a="$live" -v b="$unlocked" 'BEGIN {exit !(a < 0.5 * b)}' || fail "streamed lines' foot skate ${live}x, not below half the unlocked ${unlocked}x"
# The streamed lines, locked, are the same whatever the chunking: the same rows through the fifo
# in two parts.
rm -f "$W/in2" && mkfifo "$W/in2"
"$MAMM" stream --motion "$MOTION" --control-type wave <"$W/in2" >"$W/locked_fifo.bvh" 2>/dev/null &
pid=$!
exec 4>"$W/in2"
sine 200 40 | head -n 37 >&4
sleep 0.3
sine 200 40 | tail -n 163 >&4
exec 4>&-
wait $pid || fail "locked fifo stream exited $?"
cmp -s "$W/locked_fifo.bvh" "$W/locked_stdout.bvh" || fail "the locked lines depend on the chunking"
"$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock maybe </dev/null >/dev/null 2>"$W/lockbad.err"
[ $? = 2 ] || fail "--foot-lock maybe: not exit 2"
grep -q "option '--foot-lock' expects on or off, got 'maybe'" "$W/lockbad.err" || fail "--foot-lock maybe: $(cat "$W/lockbad.err")"

# 2. Chunking does not change the output: the same rows all at once.
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock off >"$W/once.bvh" 2>/dev/null
cmp -s "$W/once.bvh" "$W/wave_stdout.bvh" || fail "piped at once, the output differs from the fifo run"

# 3. Bad input: the line and field named, exit 1, no --out file.
printf 'value\n0.1\n0.2\nabc\n0.3\n' | "$MAMM" stream --motion "$MOTION" --control-type wave --out "$W/bad.bvh" >/dev/null 2>"$W/bad.err"
rc=$?
[ $rc = 1 ] || fail "bad wave: exit $rc, expected 1"
[ "$(cat "$W/bad.err")" = "mamm stream: stdin:4: field 1 is not a finite number: 'abc'" ] || fail "bad wave: $(cat "$W/bad.err")"
[ -e "$W/bad.bvh" ] && fail "bad wave: --out was written"
printf '1,2\n3,4\n5\n' | "$MAMM" stream --motion "$MOTION" --control-type matrix >/dev/null 2>"$W/bad2.err"
[ "$(cat "$W/bad2.err")" = "mamm stream: stdin:3: expected 2 values (as the first row), got 1" ] || fail "bad matrix: $(cat "$W/bad2.err")"
printf '0,0,0\n1,1,0.5\n2,2,0.4\n' | "$MAMM" stream --motion "$MOTION" --control-type sketch >/dev/null 2>"$W/bad3.err"
[ "$(cat "$W/bad3.err")" = "mamm stream: stdin:3: time 0.400000 s is before the previous point's 0.500000 s" ] || fail "bad sketch: $(cat "$W/bad3.err")"
sine 5 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --out "$W/short.bvh" >/dev/null 2>"$W/short.err"
[ $? = 1 ] || fail "short stream: not exit 1"
grep -q "fewer than two patches of 11" "$W/short.err" || fail "short stream: $(cat "$W/short.err")"
[ -e "$W/short.bvh" ] && fail "short stream: --out was written"

# 4. A sketch: a circle drawn in 4 s, 20 points per second; frames at 30 fps over its times.
awk 'BEGIN {for (i = 0; i <= 80; i++) {t = i / 20; printf "%.6f,%.6f,%.4f\n", 100 * cos(3.14159 * t), 100 * sin(3.14159 * t), t}}' |
  "$MAMM" stream --motion "$MOTION" --control-type sketch --out "$W/sketch.bvh" >"$W/sketch_stdout.bvh" 2>"$W/sketch.err" ||
  fail "sketch: $(cat "$W/sketch.err")"
[ "$(frame_lines "$W/sketch_stdout.bvh")" = 121 ] || fail "sketch: $(frame_lines "$W/sketch_stdout.bvh") frames, expected 121"

# 5. Audio: 3 s of a 440 Hz tone, raw float32 at 22050 Hz (perl packs native floats).
if "$MAMM" stream --help | grep -q audio; then
  perl -e 'for $i (0 .. 3 * 22050 - 1) { print pack("f", 0.5 * sin(2 * 3.14159265 * 440 * $i / 22050) * (1 + ($i / 11025) % 2)) }' >"$W/tone.f32"
  "$MAMM" stream --motion "$MOTION" --control-type audio --rate 22050 <"$W/tone.f32" >"$W/audio.bvh" 2>"$W/audio.err" ||
    fail "audio: $(cat "$W/audio.err")"
  # 1 + floor(66150 / 735) = 91 MFCC frames, as the offline reader gives.
  [ "$(frame_lines "$W/audio.bvh")" = 91 ] || fail "audio: $(frame_lines "$W/audio.bvh") frames, expected 91"
  head -c 1001 "$W/tone.f32" | "$MAMM" stream --motion "$MOTION" --control-type audio --rate 22050 >/dev/null 2>"$W/audio_bad.err"
  [ "$(cat "$W/audio_bad.err")" = "mamm stream: stdin: the input ends in the middle of a float32 sample (1001 bytes)" ] ||
    fail "bad audio: $(cat "$W/audio_bad.err")"
fi

# 6. --realtime plays a 2 s wave at 30 rows per second: it takes about 2 s, and gives the same
#    frames as the same rows piped at once.
sine 60 30 >"$W/wave2s.csv"
start=$(date +%s.%N)
"$MAMM" stream --motion "$MOTION" --control-type wave --realtime "$W/wave2s.csv" >"$W/rt.bvh" 2>"$W/rt.err" || fail "realtime: $(cat "$W/rt.err")"
took=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {print b - a}')
awk -v t="$took" 'BEGIN {exit !(t >= 1.9)}' || fail "realtime took $took s, expected about 2 s"
"$MAMM" stream --motion "$MOTION" --control-type wave <"$W/wave2s.csv" >"$W/rt_once.bvh" 2>/dev/null
cmp -s "$W/rt.bvh" "$W/rt_once.bvh" || fail "realtime output differs from the piped one"

# 7. --keyframes: a hard key holds the original's pose (every joint below the root) in its frame;
#    a soft key changes the motion; one past the stream's end does nothing; a bad file is named.
line_of() { awk -v k="$2" 'f {n++; if (n == k + 1) {print; exit}} /^Frame Time:/ {f=1}' "$1"; }
echo '{"hard": [{"output_frame": 100, "original_frame": 300}]}' >"$W/hard.json"
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock off --speed-limit 0 \
  --keyframes "$W/hard.json" >"$W/hard.bvh" 2>"$W/hard.err" || fail "hard key: $(cat "$W/hard.err")"
# Channels 7.. are the joints below the root (the root's 6 carry the re-integrated heading).
paste -d' ' <(line_of "$W/hard.bvh" 100) <(line_of "$MOTION" 300) | awk '{
  h = NF / 2; worst = 0
  for (i = 7; i <= h; i++) { d = $i - $(i + h); d -= 360 * int(d / 360); if (d > 180) d -= 360; if (d < -180) d += 360
    if (d < 0) d = -d; if (d > worst) worst = d }
  exit !(h == 96 && worst < 1e-3) }' || fail "hard key: output frame 100 is not the original's frame 300"
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock off --speed-limit 0 \
  >"$W/nokeys.bvh" 2>/dev/null
echo '{"soft": [{"output_frame": 30, "original_frame": 140}]}' >"$W/soft.json"
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock off --speed-limit 0 \
  --keyframes "$W/soft.json" >"$W/soft.bvh" 2>"$W/soft.err" || fail "soft key: $(cat "$W/soft.err")"
[ "$(frame_lines "$W/soft.bvh")" = 200 ] || fail "soft key: $(frame_lines "$W/soft.bvh") frames"
cmp -s "$W/soft.bvh" "$W/nokeys.bvh" && fail "soft key: the output did not change"
echo '{"soft": [{"output_frame": 500, "original_frame": 140}]}' >"$W/late.json"
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --foot-lock off --speed-limit 0 \
  --keyframes "$W/late.json" >"$W/late.bvh" 2>/dev/null
cmp -s "$W/late.bvh" "$W/nokeys.bvh" || fail "a soft key after the stream's end changed the output"
echo '{"soft": [{"output_frame": 30, "original_frame": 140, "weight": 0}]}' >"$W/badkey.json"
sine 200 40 | "$MAMM" stream --motion "$MOTION" --control-type wave --keyframes "$W/badkey.json" \
  --out "$W/badkey.bvh" >/dev/null 2>"$W/badkey.err"
[ $? = 1 ] || fail "bad keyframes: not exit 1"
grep -q "^mamm stream: $W/badkey.json: soft\[0\].weight" "$W/badkey.err" || fail "bad keyframes: $(cat "$W/badkey.err")"
[ -e "$W/badkey.bvh" ] && fail "bad keyframes: --out was written"

[ $fails = 0 ] && echo "stream CLI: all checks passed"
exit $((fails > 0))
