#!/usr/bin/env bash
# Quick start, command 2: install what is needed, build, run every test
# (build/ as scripts/demo.sh left it: the same flags, so what it built is reused):
# the full suite, then the codec and core suites again under ASan + UBSan,
# then a short libFuzzer run over the file readers (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)"

echo "== sanitizer build (ASan + UBSan): codec and core tests"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNFP_SANITIZE=ON \
  -DNFP_BUILD_BENCH=OFF -DNFP_WERROR="${NFP_WERROR:-ON}" >/dev/null
cmake --build build-asan --parallel "$(nproc)" --target codec_test core_test
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" -L 'codec|core'

echo "== browser tests: nfp view in headless chromium (tests/browser/)"
# npm ci installs the pinned playwright-core from the lock file; --prefer-offline
# takes it from npm's cache when it is there, so a rerun needs no network.
# NFP_REQUIRE_WASM: setup.sh installed emscripten, so the page's WebAssembly
# renderer is in this build and its tests must run, not skip.
(cd tests/browser && npm ci --prefer-offline --no-audit --no-fund --loglevel=error &&
  NFP_REQUIRE_WASM=1 node --test viewer.test.mjs)

echo "== libFuzzer smoke run over the .wlf, .npy and YAML readers (log: build-fuzz.log)"
if ! bash scripts/fuzz.sh "${NFP_FUZZ_SECONDS:-30}" > build-fuzz.log 2>&1; then
  tail -n 60 build-fuzz.log
  echo "fuzzing failed: see build-fuzz.log and build-fuzz/artifacts/"
  exit 1
fi
grep -E "^(== fuzz|Done|stat::number_of_executed_units|stat::peak_rss_mb)" build-fuzz.log
