// One input of the resample shard manifest fuzzer (resample_shard_fuzzer.cc),
// shared with resample_test, which replays the seeds and
// fuzz/regressions_resample_shard/.
#pragma once

#include <string>
#include <string_view>

#include "nfp/core/error.h"
#include "nfp/resample/shard.h"

namespace nfp::fuzz {

// Parses `text` as resample.shard.yaml. Returns false if it threw nfp::Error
// (bad input, the expected outcome), true if it parsed; then the block must
// be ShardBlock's, the cell counts the block's and the depth counts one per
// layer, or the harness aborts.
inline bool FuzzResampleShardManifest(std::string_view text) {
  resample::ResampleShardManifest m;
  try {
    m = resample::ParseResampleShardManifest(std::string(text), "fuzz.yaml");
  } catch (const Error&) {
    return false;
  }
  const resample::UvBlock want = resample::ShardBlock(m.grid, m.shard, m.shards);
  NFP_CHECK(m.block.begin == want.begin && m.block.end == want.end);
  const resample::ResampleSummary& s = m.summary;
  NFP_CHECK_EQ(s.covered_cells + s.uncovered_cells + s.outside_disk_cells,
               (m.block.end - m.block.begin) * m.grid.nk() * m.grid.nl());
  NFP_CHECK_EQ(s.depth_layer_counts.size(), s.depth_layer_m.size());
  NFP_CHECK(s.depth_undecided >= 0);
  return true;
}

}  // namespace nfp::fuzz
