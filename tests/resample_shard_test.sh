#!/usr/bin/env bash
# Sharded resampling on two local workers (issue 16): two nfp resample
# --shard processes (blocks 0/2 and 1/2 of the grid's spatial cells) run at
# the same time with different thread counts; nfp merge-shards must write the
# light field, its variances and coverage byte-identical to one process's
# (every .npy compared with cmp) and the same JSON summary but for the
# seconds, and must refuse an incomplete set of shards. A cluster runs the
# same commands as a job array (docs/scaling.md).
# Usage: resample_shard_test.sh NFP_BINARY SOURCE_DIR
set -euo pipefail
nfp="$1"
src="$2"
source "$(dirname "$0")/shard_lib.sh"
shard_test_begin resample_shard_test

# The default rig at test size: 12 positions, 1 intrinsics view, 160 x 120.
test_rig "$src" 12 1 "$work/rig.yaml"
"$nfp" simulate --rig "$work/rig.yaml" --scene lamp --no-truth --threads 2 -o "$work/capture" >/dev/null
# The presets' method (depth, its range from the pilot sweep, 4^2 spatial
# points) on the nominal calibration (no calibration step needed).
res=("$nfp" resample "$work/capture" --calibration nominal --method depth --grid 8,8,8,8 --spatial-subsamples 4)

mkdir -p "$work/one" "$work/merged" "$work/bad"
"${res[@]}" --threads 2 -o "$work/one/field.npy" --json "$work/one.json" >/dev/null
# Worker 0 with one thread, worker 1 with two: the thread count must not matter.
worker() { "${res[@]}" --threads $(($1 + 1)) --shard "$1/2" -o "$work/shard$1" >/dev/null; }
two_workers worker
"$nfp" merge-shards "$work/shard1" "$work/shard0" -o "$work/merged/field.npy" --json "$work/merged.json" >/dev/null
for f in field field_variance field_noise_variance field_calibration_variance field_coverage; do
  cmp "$work/one/$f.npy" "$work/merged/$f.npy" || fail "$f.npy differs from one process's"
done
[ "$(stat -c %s "$work/one/field.npy")" -gt 16000 ] || fail "the light field is too small to compare"
# The summaries agree but for the times and the threads.
strip() { grep -v -e '"seconds"' -e '"read_seconds"' -e '"threads"' "$1"; }
diff <(strip "$work/one.json") <(strip "$work/merged.json") || fail "the merged summary differs from one process's"
grep -q '"covered_cells": [1-9]' "$work/merged.json" || fail "nothing covered: nothing compared"

# Refused: one shard missing; a block for another grid.
if "$nfp" merge-shards "$work/shard0" -o "$work/bad/field.npy" 2>"$work/err1"; then fail "merged a missing shard"; fi
grep -q "shard(s) 1 missing" "$work/err1" || fail "missing shard: unexpected error: $(cat "$work/err1")"
[ ! -e "$work/bad/field.npy" ] || fail "a refused merge left a light field behind"
if "$nfp" resample "$work/capture" --calibration nominal --method splat --grid 8 --shard 0/2 -o "$work/splat" \
    2>"$work/err2"; then fail "sharded splat"; fi
grep -q "pull-push" "$work/err2" || fail "splat: unexpected error: $(cat "$work/err2")"
echo "resample_shard_test: merged light field byte-identical to one process's"
