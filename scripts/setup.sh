#!/usr/bin/env bash
# Installs every Debian 12 package nearfield needs. Idempotent, non-interactive.
# Usage: scripts/setup.sh   (as root, or with sudo available)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  clang libclang-rt-14-dev        # sanitizer and libFuzzer builds
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libzstd-dev libxxhash-dev libzfp-dev
  libopenimageio-dev openimageio-tools
  libopencv-dev libceres-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox                     # the report's plots (SVG)
  ccache                          # faster rebuilds (used when present)
  python3
  nodejs                          # tools/ies-check: the web renderers' IES readers (photometry tests)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

# The pinned npm packages of tools/ies-check (three.js and Babylon.js, whose
# IES loaders the photometry tests run offline); npm comes with nodejs from
# some sources and as Debian's own package otherwise.
install_npm_tools() {
  command -v npm >/dev/null || $SUDO apt-get install -y -qq --no-install-recommends npm
  local dir
  dir="$(cd "$(dirname "$0")/.." && pwd)/tools/ies-check"
  if [ ! -d "$dir/node_modules/three" ] || [ ! -d "$dir/node_modules/@babylonjs/core" ]; then
    echo "setup: installing tools/ies-check (npm ci)"
    (cd "$dir" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
  fi
}

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  install_npm_tools
  exit 0
fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_npm_tools
