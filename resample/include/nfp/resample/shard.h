// Sharded resampling (issue 16): the grid split into blocks of spatial cells,
// each resampled by its own process (a batch system's array task), the
// blocks merged into the light field one process would have made, bit for bit.
//
// A shard is a block of consecutive spatial cells v * Nu + u (ShardBlock),
// resampled with ResampleOptions::uv_begin / uv_end, so its cells are those
// of the whole resampling (resample.h). A shard directory holds:
//   resample.shard.yaml   what the merge checks and adds up: the shard's
//                         index and count, the grid, the block, an opaque
//                         `run` text (the inputs and options, which every
//                         shard of a run must share), the summary's counts;
//   radiance.npy, noise_variance.npy, calibration_variance.npy
//                         the block's cells, '<f4', shape (C, Nl, Nk, B):
//                         channel, then lambda, kappa, then the block's
//                         spatial cells in order (B = uv_end - uv_begin);
//   coverage.npy          shape (Nl, Nk, B), 1 covered, 0 not.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "nfp/core/grid.h"
#include "nfp/resample/resample.h"

namespace nfp::resample {

inline constexpr const char* kResampleShardFile = "resample.shard.yaml";
inline constexpr int kResampleShardVersion = 1;

// The spatial cells [begin, end) of shard `shard` of `shards`: consecutive
// runs whose lengths differ by at most one. Throws nfp::Error (field
// "--shard") unless 0 <= shard < shards <= Nu x Nv.
struct UvBlock {
  int64_t begin = 0, end = 0;
};
UvBlock ShardBlock(const GridShape& grid, int shard, int shards);

// The manifest of one shard directory.
struct ResampleShardManifest {
  int shard = 0, shards = 1;
  GridShape grid;
  int channels = 1;
  UvBlock block;
  std::string run;          // inputs and options; equal in every shard of a run
  ResampleSummary summary;  // the block's (cell and depth counts), the whole run's otherwise
};

// Parses a manifest's text (`name` stands for the file in errors). Throws
// nfp::Error naming the file, line and field for a missing, misspelt or
// out-of-range key, a block that is not ShardBlock's, or depth counts that
// do not match the layers.
ResampleShardManifest ParseResampleShardManifest(const std::string& text, const std::string& name);

// Writes `block` (a ResampleBlock with uv_begin, uv_end = ShardBlock(grid,
// shard, shards)) as shard directory `dir`, atomically (all or nothing).
void WriteResampleShard(const std::filesystem::path& dir, int shard, int shards, const std::string& run,
                        const ResampledBlock& block);

// Reads shard directories of one run, in any order, and assembles the whole
// light field with its summary (the counts added, the seconds summed over
// the shards). Throws nfp::Error naming the directory for a shard that is
// missing or given twice, shards of different runs (grid, channels, shard
// count, `run`, the positions, saturated pixels or depth layers differ), or
// an array of the wrong shape. `run` (if not null) gets the shards' run text.
ResampledLightField MergeResampleShards(const std::vector<std::filesystem::path>& shards, std::string* run = nullptr);

}  // namespace nfp::resample
