#!/usr/bin/env bash
# nfp view's frames per second in headless chromium, level by level, against
# nfp render's time for the same frames (tests/browser/bench.mjs).
# Usage: scripts/viewer_bench.sh [FILE.wlf] [FRAMES]   (default: the browser
# tests' analytic 16^4 RGB field, 30 frames per level). Needs a build.
set -euo pipefail
cd "$(dirname "$0")/.."
args=()
[ $# -ge 1 ] && args+=("$(realpath "$1")")
[ $# -ge 2 ] && args+=("$2")
cd tests/browser
[ -d node_modules/playwright-core ] || npm ci --prefer-offline --no-audit --no-fund --loglevel=error
node bench.mjs "${args[@]}"
