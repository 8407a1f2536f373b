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
work="$(mktemp -d "${TMPDIR:-/tmp}/nfp_shard_test_$$_XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "shard_test: $*" >&2; exit 1; }

# The default rig at test size: 5 positions, 3 intrinsics views, 160 x 120.
sed -e 's/count: 80/count: 5/' -e 's/views: 12/views: 3/' \
    -e 's/width_px: 640/width_px: 160/' -e 's/height_px: 480/height_px: 120/' \
    -e 's/fx: 700/fx: 175/' -e 's/fy: 700/fy: 175/' -e 's/cx: 319.5/cx: 79.5/' -e 's/cy: 239.5/cy: 59.5/' \
    "$src/sim_rigs/default.yaml" > "$work/rig.yaml"
grep -q "count: 5" "$work/rig.yaml" || fail "sim_rigs/default.yaml no longer has 'count: 80'"
sim=("$nfp" simulate --rig "$work/rig.yaml" --scene lamp --no-truth --threads 1)

"${sim[@]}" -o "$work/one" >/dev/null
"${sim[@]}" --shard 0/2 -o "$work/shard0" >/dev/null &
worker0=$!
"${sim[@]}" --shard 1/2 -o "$work/shard1" >/dev/null &
worker1=$!
wait "$worker0" || fail "worker 0 failed"
wait "$worker1" || fail "worker 1 failed"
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
