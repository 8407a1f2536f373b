#!/usr/bin/env bash
# Quick start, command 1: install what the nfp tool needs, build only nfp and
# the libraries it links (no tests, no benchmarks), run the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --demo
NFP_BUILD_TESTS=OFF NFP_BUILD_BENCH=OFF bash scripts/build.sh nfp
./build/cli/nfp demo -o demo_out "$@"
