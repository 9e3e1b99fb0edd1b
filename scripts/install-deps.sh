#!/usr/bin/env bash
# Installs the Debian 12 packages mamm needs to build, test and run (only those missing).
# Run as root or with sudo available. Used by scripts/demo.sh and scripts/test.sh.
set -euo pipefail
# The studio's packages first (cpp-httplib, chromium, node/npm, npm ci in web/): quick when present.
bash "$(dirname "${BASH_SOURCE[0]}")/install-studio-deps.sh"
packages=(
  build-essential cmake ninja-build pkg-config git   # toolchain
  libeigen3-dev                                      # linear algebra (Eigen 3.4)
  nlohmann-json3-dev                                 # JSON reports and inputs
  libstb-dev                                         # PNG heat maps (stb_image_write)
  libgtest-dev                                       # unit tests
  pybind11-dev python3-dev python3-numpy             # the Python module
  python3-pot python3-pytest                         # reference solver (POT 0.8.2) and pytest
  libsndfile1-dev libsamplerate0-dev                 # audio controls (WAV, FLAC, OGG; resampling)
  sox libsox-fmt-all                                 # tests: reference audio decoding
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root (missing: ${missing[*]})" >&2; exit 1; }
  SUDO=sudo
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
