#!/usr/bin/env bash
# Configures and builds nearfield in build/ (Release with debug info).
# NFP_WERROR=ON turns warnings into errors (CI sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build -G Ninja "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNFP_WERROR="${NFP_WERROR:-$werror}" >/dev/null
cmake --build build --parallel "$(nproc)"
