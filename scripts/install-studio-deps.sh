#!/usr/bin/env bash
# Installs what the studio (mamm-studio, web/) and its tests need on Debian 12, only what is
# missing: cpp-httplib (the server), Node.js and npm (the tests), Debian's chromium (the browser
# end-to-end test), and web/node_modules (three.js, playwright-core and the glTF tests'
# gltf-validator, exactly as web/package-lock.json pins them). Quick and silent when everything
# is present. Never downloads a browser of its own: playwright-core drives /usr/bin/chromium.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/lib-apt.sh"
packages=(libcpp-httplib-dev nlohmann-json3-dev chromium)
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)
apt_install_missing install-studio-deps "${packages[@]}"

# web/node_modules: npm ci when it is missing or older than the lock file.
web="$root/web"
stamp="$web/node_modules/.package-lock.json"
if [[ ! -f "$stamp" || "$web/package-lock.json" -nt "$stamp" || ! -f "$web/node_modules/three/build/three.module.js" ||
      ! -f "$web/node_modules/playwright-core/index.mjs" ||
      ! -f "$web/node_modules/gltf-validator/package.json" ]]; then
  echo "install-studio-deps: npm ci in web/"
  (cd "$web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
else
  echo "install-studio-deps: web/node_modules present"
fi
