#!/usr/bin/env bash
# Installs the Debian 12 packages mamm needs to build, test and run (only those missing).
# Run as root or with sudo available. Used by scripts/demo.sh, scripts/test.sh and
# scripts/test-sanitize.sh.
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
source "$here/lib-apt.sh"
# The studio's packages first (cpp-httplib, chromium, node/npm, npm ci in web/): quick when present.
bash "$here/install-studio-deps.sh"
packages=(
  build-essential cmake ninja-build pkg-config git   # toolchain
  ccache                                             # compiler cache (MAMM_CCACHE): the pip test reuses the build's objects
  libeigen3-dev                                      # linear algebra (Eigen 3.4)
  nlohmann-json3-dev                                 # JSON reports and inputs
  libstb-dev                                         # PNG heat maps (stb_image_write)
  libgtest-dev                                       # unit tests
  pybind11-dev python3-dev python3-numpy             # the Python module
  python3-pot python3-pytest                         # reference solver (POT 0.8.2) and pytest
  libsndfile1-dev libsoxr-dev                        # audio controls (WAV, FLAC, OGG; resampling)
  sox libsox-fmt-all                                 # tests: reference audio decoding
  clang libclang-rt-14-dev                           # the fuzz targets (libFuzzer, clang's ASan/UBSan)
  clang-format                                       # scripts/check-format.sh (CI checks the formatting)
  blender                                            # tests/blender: the add-on, headless (Blender 3.4)
  assimp-testmodels                                  # tests: real BVH files (Boxing_Toes.bvh has an extra frame line)
  python3-pip python3-venv python3-setuptools python3-wheel   # tests: `pip install .` into a venv
)
apt_install_missing install-deps "${packages[@]}"
