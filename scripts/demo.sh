#!/usr/bin/env bash
# Quick start, command 1: install what is needed, build, run the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/cli/nfp demo -o demo_out "$@"
