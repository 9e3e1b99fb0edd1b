#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run the main job on the
# bundled sample data. Results go to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release
# The CLI and the studio (the tests, benchmarks and Python module build with scripts/test.sh or
# `cmake --build --preset release`).
cmake --build --preset release --target mamm mamm-studio
mkdir -p out
./build/release/apps/mamm/mamm inspect data/cmu_01_01_30fps.bvh
# The first 8 s of CMU 01_01 (forward hops) re-timed to follow a sine whose period shrinks
# from 2 s to 0.67 s: the hops start slow and get faster.
./build/release/apps/mamm/mamm align --motion data/cmu_01_01_30fps.bvh --range 0:8 \
  --control data/wave_chirp.json --out out/demo_hops_chirp.bvh --report out/demo_report.json --plots out/plots
echo "demo: done. Open out/demo_hops_chirp.bvh in Blender with the mamm add-on (blender/README.md),"
echo "      read out/demo_report.json, and look at out/plots/*.png (D_Y, D_Xout, plan)."
