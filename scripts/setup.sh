#!/usr/bin/env bash
# Installs every Debian 12 package nearfield needs. Idempotent, non-interactive.
# Usage: scripts/setup.sh [--demo]   (as root, or with sudo available)
#   --demo: only what building and running the nfp tool needs (scripts/demo.sh);
#           without it, also the tests', benchmarks' and fuzzers' packages.
set -euo pipefail

packages=(                        # the nfp tool: build and run
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libzstd-dev libxxhash-dev
  libopenimageio-dev
  libopencv-dev libceres-dev
  libopencv-contrib-dev           # cv::aruco (ChArUco detection); libopencv-dev pulls it in, named as used directly
  gnuplot-nox                     # the report's plots (SVG)
  libcpp-httplib-dev              # nfp view's loopback HTTP server
  ccache                          # faster rebuilds (used when present)
)
if [ "${1:-}" != "--demo" ]; then
  packages+=(                     # tests, benchmarks, fuzzing, generated docs
    clang libclang-rt-14-dev      # sanitizer and libFuzzer builds
    libzfp-dev openimageio-tools
    libgtest-dev libgmock-dev libbenchmark-dev
    python3
    chromium                      # nfp view's browser tests (headless, tests/browser/)
    emscripten                    # nfp view's in-page renderer (viewer/wasm/, WebAssembly); the demo does without
  )
fi

# Node.js and npm drive the browser tests (playwright-core, pinned in
# tests/browser/package-lock.json) and tools/ies-check (the photometry tests'
# IES readers); Debian's packages unless a node with npm
# is already installed (e.g. from another source, which Debian's would clash with).
[ "${1:-}" = "--demo" ] || command -v npm >/dev/null || packages+=(nodejs npm)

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
  [ "${1:-}" = "--demo" ] || install_npm_tools
  exit 0
fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
[ "${1:-}" = "--demo" ] || install_npm_tools
