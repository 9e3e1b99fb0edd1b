#!/usr/bin/env bash
# Regenerates data/cmu_01_01_30fps.bvh from Debian's assimp-testmodels package: an exact frame
# decimation of CMU take 01_01 (120 fps -> 30 fps). Every 4th frame line is kept verbatim and the
# Frame Time is multiplied by 4, so every number is one of the original file's numbers.
set -euo pipefail
data=${1:-"$(dirname "$0")/../data"}
out=$data/cmu_01_01_30fps.bvh

# decimate SRC OUT MAX_FRAMES: every 4th frame line of SRC verbatim (at most MAX_FRAMES of them,
# 0 = all), Frame Time x 4.
decimate() {
  local src=$1 dst=$2 max=$3
  if [[ ! -f $src ]]; then
    echo "make-sample-data: $src is missing; install it with: apt-get install assimp-testmodels" >&2
    exit 1
  fi
  local tmp
  tmp=$(mktemp "$dst.tmp-XXXXXX")
  awk -v max="$max" '
    BEGIN { state = "hier" }
    state == "hier" { sub(/\r$/, ""); print; if ($1 == "MOTION") state = "frames"; next }
    state == "frames" && $1 == "Frames:" { total = $2; next }
    state == "frames" && $1 == "Frame" {
      n = int((total + 3) / 4); if (max > 0 && n > max) n = max
      printf "Frames: %d\nFrame Time: %.7f\n", n, $3 * 4; state = "data"; i = 0; kept = 0; next }
    state == "data" { sub(/\r$/, ""); if (i % 4 == 0 && kept < n) { print; kept++ } i++ }
  ' "$src" > "$tmp"
  chmod 644 "$tmp"
  mv "$tmp" "$dst"
  echo "wrote $dst"
}
decimate /usr/share/assimp/models/BVH/01_01.bvh "$out" 0
# CMU 01_03 (the same subject, another take), first 12 s: the motion-to-motion example's control.
decimate /usr/share/assimp/models/BVH/01_03.bvh "$data/cmu_01_03_30fps_12s.bvh" 360

# data/wave_chirp.json: the demo's control, a sine whose period shrinks linearly from 60 to 20
# frames over 10 s at 30 fps (made here, not third-party data).
wave=$data/wave_chirp.json
awk 'BEGIN {
  n = 300; pi = 3.14159265358979; phase = 0; printf "{\"fps\": 30, \"values\": [";
  for (t = 0; t < n; t++) {
    period = 60 - 40 * t / (n - 1);
    printf "%s%.6f", (t ? ", " : ""), sin(phase); phase += 2 * pi / period;
  }
  printf "]}\n" }' > "$wave"
echo "wrote $wave"
