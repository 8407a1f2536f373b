#!/usr/bin/env bash
# Configures and builds nearfield in build/ (Release with debug info).
# Usage: scripts/build.sh [TARGET...]   (no target: everything)
#   NFP_BUILD_TESTS=OFF, NFP_BUILD_BENCH=OFF leave the test suites and the
#   benchmarks out of the configuration (scripts/demo.sh does; their packages
#   need not be installed then).
# Warnings are errors in every build this script makes, with or without CI:
# Debian 12's GCC 12 builds the tree warning-free (CI checks it), and flags
# that do not change mean scripts/test.sh recompiles nothing scripts/demo.sh
# compiled. NFP_WERROR=OFF for a compiler that warns where GCC 12 does not.
set -euo pipefail
cd "$(dirname "$0")/.."
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build -G Ninja "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DNFP_WERROR="${NFP_WERROR:-ON}" -DNFP_BUILD_TESTS="${NFP_BUILD_TESTS:-ON}" \
  -DNFP_BUILD_BENCH="${NFP_BUILD_BENCH:-ON}" >/dev/null
targets=()
[ $# -gt 0 ] && targets=(--target "$@")
cmake --build build --parallel "$(nproc)" "${targets[@]}"
