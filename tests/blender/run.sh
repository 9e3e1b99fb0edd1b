#!/usr/bin/env bash
# Runs tests/blender/test_addon.py in Blender, headless, with a fresh user folder (the add-on is
# installed there, not in $HOME). Exit 77 (CTest: skipped) only when blender is not installed or
# MAMM_REQUIRE_DIR (the shared data) is set and absent.
# Usage: run.sh ADDON_ZIP MODULE_DIR WORK_DIR -- <test_addon.py arguments>
set -euo pipefail
if ! command -v blender > /dev/null; then
  echo "blender not found (scripts/install-deps.sh installs Debian's blender)"
  exit 77
fi
if [[ -n ${MAMM_REQUIRE_DIR:-} && ! -d $MAMM_REQUIRE_DIR ]]; then
  echo "$MAMM_REQUIRE_DIR not found: shared data absent, skipped"
  exit 77
fi
zip=$1 module=$2 work=$3
shift 4
rm -rf "$work" && mkdir -p "$work"
export BLENDER_USER_SCRIPTS="$work/scripts" BLENDER_USER_CONFIG="$work/config"
# No PYTHONPATH: the test reaches the module through the add-on's preference.
unset PYTHONPATH
exec blender -b --factory-startup --python-exit-code 1 \
  --python "$(dirname "$0")/test_addon.py" -- --zip "$zip" --module-dir "$module" "$@"
