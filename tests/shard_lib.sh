# Shared by tests/shard_test.sh and tests/resample_shard_test.sh (sourced,
# not run): the scratch directory, the failure message, the default rig at
# test size and the two workers run at once.

# shard_test_begin NAME: $work, a fresh directory removed on exit, and
# fail(), which names the test.
shard_test_begin() {
  test_name="$1"
  work="$(mktemp -d "${TMPDIR:-/tmp}/nfp_${test_name}_$$_XXXXXX")"
  trap 'rm -rf "$work"' EXIT
}
fail() { echo "$test_name: $*" >&2; exit 1; }

# test_rig SOURCE_DIR POSITIONS INTRINSICS_VIEWS OUT: sim_rigs/default.yaml
# with that many positions and intrinsics views and a 160 x 120 camera (the
# focal length and principal point scaled with it).
test_rig() {
  local src="$1" positions="$2" views="$3" out="$4"
  sed -e "s/count: 80/count: $positions/" -e "s/views: 12/views: $views/" \
      -e 's/width_px: 640/width_px: 160/' -e 's/height_px: 480/height_px: 120/' \
      -e 's/fx: 700/fx: 175/' -e 's/fy: 700/fy: 175/' -e 's/cx: 319.5/cx: 79.5/' -e 's/cy: 239.5/cy: 59.5/' \
      "$src/sim_rigs/default.yaml" > "$out"
  grep -q "count: $positions" "$out" || fail "sim_rigs/default.yaml no longer has 'count: 80'"
}

# two_workers FUNCTION: runs `FUNCTION 0` and `FUNCTION 1` (shards 0/2 and
# 1/2) at the same time and fails if either does.
two_workers() {
  "$1" 0 &
  local worker0=$!
  "$1" 1 &
  local worker1=$!
  wait "$worker0" || fail "worker 0 failed"
  wait "$worker1" || fail "worker 1 failed"
}
