#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run the main job on the
# bundled sample data. Results go to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
mkdir -p out
./build/release/apps/mamm/mamm inspect data/cmu_01_01_30fps.bvh
./build/release/apps/mamm/mamm convert data/cmu_01_01_30fps.bvh out/cmu_01_01_safe.bvh
echo "demo: done; open out/cmu_01_01_safe.bvh in Blender (File > Import > BVH) or any BVH viewer"
