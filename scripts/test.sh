#!/usr/bin/env bash
# The README's second command (and CI's): install what is missing, build with warnings as
# errors, and run every test (GoogleTest, CLI and pytest cases, all through CTest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset ci
cmake --build --preset ci
ctest --preset ci -j2
