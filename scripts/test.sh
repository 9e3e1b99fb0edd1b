#!/usr/bin/env bash
# The README's second command (and CI's): install what is missing, build with warnings as
# errors, and run every test (GoogleTest, CLI and pytest cases, all through CTest); then the same
# suite built with ASan + UBSan (scripts/test-sanitize.sh, build/asan) and each libFuzzer target on
# its seeds and regression inputs, then for a fixed number of executions from a fixed seed
# (scripts/fuzz.sh --ctest, build/fuzz). It starts by checking that the C++ sources are
# clang-formatted (scripts/check-format.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/check-format.sh
cmake --preset ci
cmake --build --preset ci
ctest --preset ci -j2
bash scripts/test-sanitize.sh
bash scripts/fuzz.sh --ctest
