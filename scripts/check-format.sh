#!/usr/bin/env bash
# Checks that every C++ source and header tracked by git is formatted by the repo's .clang-format
# (clang-format 14, Debian's `clang-format` package). Run `bash scripts/check-format.sh --fix` to
# format them in place. Exits 1 and lists the files that differ otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null; then
  echo "check-format.sh: clang-format not found (apt-get install clang-format, or bash scripts/install-deps.sh)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h')
if [[ "${1:-}" == "--fix" ]]; then
  # Names the files it changed (clang-format -i leaves the others untouched anyway).
  changed=()
  for f in "${files[@]}"; do
    if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then
      clang-format -i "$f"
      changed+=("$f")
    fi
  done
  echo "check-format.sh: formatted ${#changed[@]} of ${#files[@]} files"
  if [[ ${#changed[@]} -gt 0 ]]; then printf '  %s\n' "${changed[@]}"; fi
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [[ ${#bad[@]} -gt 0 ]]; then
  echo "check-format.sh: ${#bad[@]} of ${#files[@]} files are not clang-formatted (bash scripts/check-format.sh --fix):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "check-format.sh: all ${#files[@]} C++ files are clang-formatted"
