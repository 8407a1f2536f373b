#!/usr/bin/env bash
# Builds the .wlf reader fuzzer (clang, libFuzzer, ASan + UBSan) in build-fuzz/
# and runs it on a copy of fuzz/corpus/ plus fuzz/regressions/.
# Usage: scripts/fuzz.sh [seconds=60]
# A crash leaves its input in build-fuzz/artifacts/; commit it to
# fuzz/regressions/ with the fix (codec_test's WlfRegressions replays them).
set -euo pipefail

seconds="${1:-60}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build-fuzz"

CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DNFP_FUZZ=ON -DNFP_BUILD_TESTS=OFF -DNFP_BUILD_BENCH=OFF >/dev/null
ninja -C "$build" wlf_reader_fuzzer make_wlf_corpus

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
if compgen -G "$root/fuzz/corpus/*.wlf" >/dev/null; then
  cp "$root"/fuzz/corpus/*.wlf "$work"/
else
  "$build/fuzz/make_wlf_corpus" "$work"
fi
mkdir -p "$build/artifacts"

# -rss_limit_mb: the reader's caps bound allocations by a multiple of the
# input size; 2 GiB (the default) stays as the alarm for one that does not.
"$build/fuzz/wlf_reader_fuzzer" -max_total_time="$seconds" -max_len=16384 -rss_limit_mb=2048 \
  -timeout=10 -print_final_stats=1 -artifact_prefix="$build/artifacts/" \
  "$work" "$root/fuzz/regressions"
