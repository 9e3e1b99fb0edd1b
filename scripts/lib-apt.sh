# Sourced by scripts/install-deps.sh and scripts/install-studio-deps.sh (not run on its own).
#
#   apt_install_missing WHO PACKAGE...
#
# Installs, with apt-get (through sudo when not root), those of the Debian packages that dpkg does
# not list as installed; prints "WHO: installing ..." first, or "WHO: all N packages present" when
# nothing is missing. Fails when packages are missing and there is neither root nor sudo.
apt_install_missing() {
  local who=$1
  shift
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]} == 0)); then
    echo "$who: all $# packages present"
    return 0
  fi
  local sudo=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "$who: run as root (missing: ${missing[*]})" >&2; return 1; }
    sudo=(sudo)
  fi
  echo "$who: installing ${missing[*]}"
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}
