#!/usr/bin/env bash
# Installs what the studio (mamm-studio, web/) and its tests need on Debian 12, only what is
# missing: cpp-httplib (the server), Node.js and npm (the tests), Debian's chromium (the browser
# end-to-end test), and web/node_modules (three.js and playwright-core, exactly as
# web/package-lock.json pins them). Quick and silent when everything is present. Never downloads a
# browser of its own: playwright-core drives /usr/bin/chromium.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
packages=(libcpp-httplib-dev nlohmann-json3-dev chromium)
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} > 0)); then
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "install-studio-deps: run as root (missing: ${missing[*]})" >&2; exit 1; }
    SUDO=sudo
  fi
  echo "install-studio-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# web/node_modules: npm ci when it is missing or older than the lock file.
web="$root/web"
stamp="$web/node_modules/.package-lock.json"
if [[ ! -f "$stamp" || "$web/package-lock.json" -nt "$stamp" || ! -f "$web/node_modules/three/build/three.module.js" ||
      ! -f "$web/node_modules/playwright-core/index.mjs" ]]; then
  echo "install-studio-deps: npm ci in web/"
  (cd "$web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
else
  echo "install-studio-deps: all present (${packages[*]}, web/node_modules)"
fi
