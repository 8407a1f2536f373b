#!/usr/bin/env bash
# Sharded simulation on two local workers (issue 16): two nfp simulate
# processes, shards 0/2 and 1/2, run at the same time; nfp merge-shards must
# make a capture byte-identical (every file, the same file set) to one
# process's for the same seed, and must refuse an incomplete or overlapping
# set of shards. A cluster runs the same commands as a job array (docs/scaling.md).
# Usage: shard_test.sh NFP_BINARY SOURCE_DIR
set -euo pipefail
nfp="$1"
src="$2"
source "$(dirname "$0")/shard_lib.sh"
shard_test_begin shard_test

# The default rig at test size: 5 positions, 3 intrinsics views, 160 x 120.
test_rig "$src" 5 3 "$work/rig.yaml"
sim=("$nfp" simulate --rig "$work/rig.yaml" --scene lamp --no-truth --threads 1)
worker() { "${sim[@]}" --shard "$1/2" -o "$work/shard$1" >/dev/null; }

"${sim[@]}" -o "$work/one" >/dev/null
two_workers worker
[ ! -e "$work/shard1/intrinsics" ] || fail "shard 1 rendered the intrinsics views (shard 0's)"
"$nfp" merge-shards "$work/shard1" "$work/shard0" -o "$work/merged"
diff -r "$work/one" "$work/merged" || fail "the merged capture differs from one process's"
[ "$(find "$work/one" -type f | wc -l)" -gt 10 ] || fail "the capture has too few files to compare"

# Refused: one shard missing, one shard twice.
if "$nfp" merge-shards "$work/shard0" -o "$work/bad1" 2>"$work/err1"; then fail "merged a missing shard"; fi
grep -q "do not make a whole capture" "$work/err1" || fail "missing shard: unexpected error: $(cat "$work/err1")"
if "$nfp" merge-shards "$work/shard0" "$work/shard0" -o "$work/bad2" 2>"$work/err2"; then fail "merged a shard twice"; fi
grep -q "is in two shards" "$work/err2" || fail "duplicated shard: unexpected error: $(cat "$work/err2")"
[ ! -e "$work/bad1" ] && [ ! -e "$work/bad2" ] || fail "a refused merge left a capture behind"
echo "shard_test: merged capture byte-identical to one process's"
