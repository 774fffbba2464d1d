#!/usr/bin/env bash
# Installs the Debian 12 packages the bench needs, if any is missing. Sourced by main.sh and
# test.sh; safe to run again (it does nothing when everything is there).
set -euo pipefail

HIL_PACKAGES=(
  build-essential cmake pkg-config ninja-build clang-14 libclang-rt-14-dev
  libeigen3-dev liborocos-kdl-dev liburdfdom-dev
  libbullet-dev libyaml-cpp-dev libcli11-dev
  libosmesa6-dev libpng-dev libsodium-dev
  chromium
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 libxml2-utils clang-format
  procps util-linux  # pgrep; taskset, chrt, setsid: scripts/test.sh's sanitizer build lane
)

missing=()
# Node.js and npm run the official MCAP reader in a test. This machine kind ships NodeSource's
# nodejs, which bundles npm and conflicts with Debian's npm package, so install Debian's pair
# only where no node/npm is on the PATH.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  HIL_PACKAGES+=(nodejs npm)
fi
for p in "${HIL_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
