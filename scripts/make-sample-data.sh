#!/usr/bin/env bash
# Regenerates data/cmu_01_01_30fps.bvh from Debian's assimp-testmodels package: an exact frame
# decimation of CMU take 01_01 (120 fps -> 30 fps). Every 4th frame line is kept verbatim and the
# Frame Time is multiplied by 4, so every number is one of the original file's numbers.
set -euo pipefail
src=/usr/share/assimp/models/BVH/01_01.bvh
out=${1:-"$(dirname "$0")/../data/cmu_01_01_30fps.bvh"}
if [[ ! -f $src ]]; then
  echo "make-sample-data: $src is missing; install it with: apt-get install assimp-testmodels" >&2
  exit 1
fi
tmp=$(mktemp "$out.tmp-XXXXXX")
awk '
  BEGIN { state = "hier"; kept = 0 }
  state == "hier" { sub(/\r$/, ""); print; if ($1 == "MOTION") state = "frames"; next }
  state == "frames" && $1 == "Frames:" { total = $2; next }
  state == "frames" && $1 == "Frame" { n = int((total + 3) / 4); printf "Frames: %d\nFrame Time: %.7f\n", n, $3 * 4; state = "data"; i = 0; next }
  state == "data" { sub(/\r$/, ""); if (i % 4 == 0) print; i++ }
' "$src" > "$tmp"
chmod 644 "$tmp"
mv "$tmp" "$out"
echo "wrote $out"

# data/wave_chirp.json: the demo's control, a sine whose period shrinks linearly from 60 to 20
# frames over 10 s at 30 fps (made here, not third-party data).
wave=$(dirname "$out")/wave_chirp.json
awk 'BEGIN {
  n = 300; pi = 3.14159265358979; phase = 0; printf "{\"fps\": 30, \"values\": [";
  for (t = 0; t < n; t++) {
    period = 60 - 40 * t / (n - 1);
    printf "%s%.6f", (t ? ", " : ""), sin(phase); phase += 2 * pi / period;
  }
  printf "]}\n" }' > "$wave"
echo "wrote $wave"
