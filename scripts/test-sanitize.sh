#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (the `asan` preset:
# RelWithDebInfo, MAMM_SANITIZE=ON (UBSan without its null and alignment checks: see
# CMakeLists.txt), warnings as errors, Python and benchmarks off) and run through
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
# Three of the clean-motion families run 20 alignments each and take 1.5-3 min under ASan; the
# Character Creator family and the foot-lock case cover the same code (the normal suite runs all).
# studio_e2e_live checks what a user sees while drawing (frames on screen while the pen is down,
# latency under 2 s): a sanitizer's slowdown makes the page fall behind (a median of 4.8 s), so
# it runs in the normal suite only; the live server's logic runs here in studio_live.
# Tests that time what a user sees (the studio's follow-the-pen lag) keep their functional checks
# under a sanitizer and loosen their time bounds, which the sanitizer's slowdown and a busy
# machine decide, not the commit (MAMM_SANITIZED).
export MAMM_SANITIZED=1
ctest --preset asan -j2 -E '^(test_pipeline\.CleanMotion\.(CmuCgspeed|SecondLife|BundledWalk)|studio_e2e_live)$'
