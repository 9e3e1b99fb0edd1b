#!/usr/bin/env bash
# package_pip_venv (tests/package/CMakeLists.txt): `pip install .` of this source tree into a fresh
# virtual environment of Debian's Python (--system-site-packages, for numpy), offline
# (--no-build-isolation --no-deps --no-index), then `import mamm` and an alignment from another
# folder, checking that the module imported is the installed one.
#   pip_venv.sh SOURCE_DIR WORK_DIR CLIP
# CMAKE_ARGS is passed on to the module's CMake build, which happens in MAMM_PIP_BUILD_DIR (default
# WORK_DIR/cmake).
set -euo pipefail
src="$1"; work="$2"; clip="$(realpath "$3")"
rm -rf "$work"
mkdir -p "$work/elsewhere"
start=$(date +%s)
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
py="$work/venv/bin/python"
if ! MAMM_PIP_BUILD_DIR="${MAMM_PIP_BUILD_DIR:-$work/cmake}" "$py" -m pip install --no-build-isolation --no-deps --no-index \
     --disable-pip-version-check "$src" >"$work/pip.log" 2>&1; then
  cat "$work/pip.log"
  echo "pip_venv: pip install failed (log above)" >&2
  exit 1
fi
built=$(date +%s)
cd "$work/elsewhere"
"$py" - "$work/venv" "$clip" <<'PY'
import os, sys
import numpy as np
import mamm

venv, clip = sys.argv[1], sys.argv[2]
where = os.path.realpath(mamm.__file__)
assert where.startswith(os.path.realpath(venv) + os.sep), f"imported {where}, not the venv's"
motion = mamm.read_bvh(clip)
control = np.sin(2 * np.pi * np.arange(90) / 30.0)
out, plan, report = mamm.align(motion, control, stages=1, rounds=2)
assert out.frames == 90, out.frames
assert report["status"] == "success", report["status"]
mamm.write_bvh("out.bvh", out)
back = mamm.read_bvh("out.bvh")
assert back.frames == 90 and back.joints == motion.joints
print(f"import mamm from {where}: aligned {out.frames} frames")
PY
end=$(date +%s)
echo "pip_venv: venv + pip install $((built - start)) s, import + alignment $((end - built)) s"
