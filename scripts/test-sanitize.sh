#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (the `asan` preset:
# RelWithDebInfo, MAMM_SANITIZE=ON, warnings as errors, Python and benchmarks off) and run through
# CTest. CI runs it after the normal build (scripts/test.sh). Any ASan or UBSan report fails the
# test that triggered it; leaks are reported at exit (LeakSanitizer).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# Make every report fatal and readable; callers may set their own options instead.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cmake --preset asan
cmake --build --preset asan
ctest --preset asan -j2
