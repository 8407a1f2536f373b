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
  libcpp-httplib-dev              # nfp view's loopback HTTP server
  chromium                        # nfp view's browser tests (headless, tests/browser/)
  ccache                          # faster rebuilds (used when present)
  python3
)

# Node.js and npm drive the browser tests (playwright-core, pinned in
# tests/browser/package-lock.json); Debian's packages unless a node with npm
# is already installed (e.g. from another source, which Debian's would clash with).
command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
