// Sharded resampling (resample/shard.h): blocks of the grid's spatial cells
// resampled apart and merged must be the whole resampling, bit for bit.
#include "nfp/resample/shard.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/npy.h"
#include "fuzz/resample_shard_fuzz.h"
#include "resample/test_captures.h"

namespace nfp::resample {
namespace {

namespace fs = std::filesystem;
using testing::SimulatedCapture;
using testing::TestRoot;
using testing::TrueCalibration;

constexpr int kPositions = 40;
// 8 x 8 spatial cells: three shards of 21, 21 and 22 cells, so the blocks
// end inside rows of the grid.
const GridShape kGrid{{8, 8, 8, 8}};

struct Case {
  std::string name;
  ResampleOptions options;
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  for (Method method : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kDepthInterpolation}) {
    ResampleOptions o;
    o.method = method;
    o.grid = kGrid;
    cases.push_back({MethodName(method), o});
  }
  // Depth with 4^2 spatial points (the heads' layers propagated inside each
  // cell) and its range from the pilot sweep, which spans the whole patch.
  ResampleOptions depth4;
  depth4.method = Method::kDepthInterpolation;
  depth4.grid = kGrid;
  depth4.spatial_subsamples_per_axis = 4;
  cases.push_back({"depth, 4^2 spatial points", depth4});
  return cases;
}

// The true calibration with a covariance, so that calibration draws run.
calibration::Calibration WithCovariance(calibration::Calibration c) {
  c.global_names = {"fx", "fy", "cx", "cy"};
  c.global_covariance = Eigen::MatrixXd::Identity(4, 4) * 0.05 * 0.05;
  c.pose_covariance.assign(c.positions.size(), Eigen::Matrix<double, 6, 6>::Identity() * 2e-5 * 2e-5);
  c.pose_global_covariance.assign(c.positions.size(), Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, 4));
  return c;
}

void ExpectSameResult(const ResampledLightField& a, const ResampledLightField& b, const std::string& what) {
  // Bit for bit: operator== on float vectors (no NaN in a light field).
  EXPECT_TRUE(a.radiance.data() == b.radiance.data()) << what;
  EXPECT_TRUE(a.noise_variance.data() == b.noise_variance.data()) << what;
  EXPECT_TRUE(a.calibration_variance.data() == b.calibration_variance.data()) << what;
  EXPECT_EQ(a.coverage, b.coverage) << what;
  const ResampleSummary &s = a.summary, &t = b.summary;
  EXPECT_EQ(s.cells, t.cells) << what;
  EXPECT_EQ(s.covered_cells, t.covered_cells) << what;
  EXPECT_EQ(s.uncovered_cells, t.uncovered_cells) << what;
  EXPECT_EQ(s.outside_disk_cells, t.outside_disk_cells) << what;
  EXPECT_EQ(s.positions_used, t.positions_used) << what;
  EXPECT_EQ(s.saturated_px, t.saturated_px) << what;
  EXPECT_EQ(s.depth_layers, t.depth_layers) << what;
  EXPECT_EQ(s.depth_layer_counts, t.depth_layer_counts) << what;
  EXPECT_EQ(s.depth_median_m, t.depth_median_m) << what;
  EXPECT_EQ(s.depth_at_patch_plane, t.depth_at_patch_plane) << what;
  EXPECT_EQ(s.depth_at_deepest, t.depth_at_deepest) << what;
  EXPECT_EQ(s.depth_undecided, t.depth_undecided) << what;
  EXPECT_EQ(s.depth_range_from_data, t.depth_range_from_data) << what;
  EXPECT_EQ(s.camera_spacing_deg, t.camera_spacing_deg) << what;
}

// Resamples `options` in `shards` blocks, writes each as a shard directory,
// merges them (given in reverse order) and returns the merge.
ResampledLightField Sharded(const acquisition::CaptureManifest& m, const calibration::Calibration& cal,
                            const Patch& patch, ResampleOptions options, int shards, const std::string& tag) {
  std::vector<fs::path> dirs;
  for (int k = shards - 1; k >= 0; --k) {
    const UvBlock block = ShardBlock(options.grid, k, shards);
    options.uv_begin = block.begin;
    options.uv_end = block.end;
    const ResampledBlock part = ResampleBlock(m, cal, patch, options);
    // The block's outputs only.
    const GridShape& g = options.grid;
    EXPECT_EQ(part.cells(), (block.end - block.begin) * g.nk() * g.nl());
    EXPECT_EQ(part.radiance.size(), static_cast<size_t>(part.cells() * part.channels));
    EXPECT_EQ(part.coverage.size(), static_cast<size_t>(part.cells()));
    if (k == shards - 1) {
      // Resample of a block: the same cells in the whole grid's arrays, the others left alone.
      const ResampledLightField whole = Resample(m, cal, patch, options);
      const int64_t spatial = int64_t{g.nu()} * g.nv();
      for (int64_t j = 0; j < g.samples(); ++j) {
        const int64_t uv = j % spatial, kl = j / spatial;
        if (uv < block.begin || uv >= block.end) {
          EXPECT_EQ(whole.coverage[static_cast<size_t>(j)], 0);
          continue;
        }
        const size_t at = static_cast<size_t>(part.Index(uv, kl));
        EXPECT_EQ(whole.coverage[static_cast<size_t>(j)], part.coverage[at]);
        for (int c = 0; c < part.channels; ++c) {
          const size_t w = static_cast<size_t>(c * g.samples() + j), b = static_cast<size_t>(c * part.cells()) + at;
          EXPECT_EQ(whole.radiance.data()[w], part.radiance[b]);
          EXPECT_EQ(whole.noise_variance.data()[w], part.noise_variance[b]);
          EXPECT_EQ(whole.calibration_variance.data()[w], part.calibration_variance[b]);
        }
      }
    }
    dirs.push_back(TestRoot() / ("shard_" + tag + "_" + std::to_string(k)));
    fs::remove_all(dirs.back());
    WriteResampleShard(dirs.back(), k, shards, "run " + tag, part);
  }
  std::string run;
  ResampledLightField merged = MergeResampleShards(dirs, &run);
  EXPECT_EQ(run, "run " + tag);
  return merged;
}

TEST(Shards, BlocksTileTheSpatialCellsOnce) {
  for (int shards : {1, 2, 3, 7, 64}) {
    int64_t next = 0;
    for (int k = 0; k < shards; ++k) {
      const UvBlock b = ShardBlock(kGrid, k, shards);
      EXPECT_EQ(b.begin, next);
      EXPECT_GE(b.end - b.begin, 64 / shards);
      EXPECT_LE(b.end - b.begin, 64 / shards + 1);
      next = b.end;
    }
    EXPECT_EQ(next, 64);
  }
  EXPECT_THROW(ShardBlock(kGrid, 0, 65), Error);  // more shards than spatial cells
  EXPECT_THROW(ShardBlock(kGrid, 3, 3), Error);
}

// Every method that can be split, two and three shards, and calibration
// draws: the merge is the whole resampling, arrays and counts alike.
TEST(Shards, MergedBlocksAreTheWholeResamplingBitForBit) {
  const fs::path dir = SimulatedCapture({.name = "lamp", .scene = "lamp"}, kPositions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  const Patch& patch = m.FindPatch("opening");
  int index = 0;
  for (const Case& c : Cases()) {
    const ResampledLightField whole = Resample(m, cal, patch, c.options);
    ASSERT_GT(whole.summary.covered_cells, 0) << c.name;
    for (int shards : {2, 3}) {
      const std::string tag = std::to_string(index++);
      ExpectSameResult(Sharded(m, cal, patch, c.options, shards, tag), whole, c.name + ", " + std::to_string(shards) + " shards");
    }
  }
  // Calibration draws: each draw's engine is restricted to the same block.
  ResampleOptions draws;
  draws.method = Method::kDepthInterpolation;
  draws.grid = kGrid;
  draws.calibration_draws = 3;
  const calibration::Calibration uncertain = WithCovariance(cal);
  const ResampledLightField whole = Resample(m, uncertain, patch, draws);
  ASSERT_GT(whole.calibration_variance.Rms(), 0.0);
  ExpectSameResult(Sharded(m, uncertain, patch, draws, 3, "draws"), whole, "depth with 3 calibration draws");
}

TEST(Shards, SplatAndBadBlocksAreRefused) {
  ResampleOptions o;
  o.grid = kGrid;
  o.uv_begin = 8;
  o.uv_end = 16;
  o.method = Method::kSplat;
  EXPECT_THROW(o.Validate(), Error);
  o.method = Method::kDirectionInterpolation;
  EXPECT_NO_THROW(o.Validate());
  o.uv_end = 8;
  EXPECT_THROW(o.Validate(), Error);
  o.uv_end = 65;
  EXPECT_THROW(o.Validate(), Error);
}

// The merge refuses a set of shards that is not one whole run.
TEST(Shards, IncompleteOrMixedShardsAreRefused) {
  const fs::path dir = SimulatedCapture({.name = "lamp", .scene = "lamp"}, kPositions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  const Patch& patch = m.FindPatch("opening");
  ResampleOptions o;
  o.method = Method::kNearestCamera;
  o.grid = kGrid;
  std::vector<fs::path> dirs;
  for (int k = 0; k < 2; ++k) {
    const UvBlock block = ShardBlock(kGrid, k, 2);
    o.uv_begin = block.begin;
    o.uv_end = block.end;
    dirs.push_back(TestRoot() / ("refused_" + std::to_string(k)));
    fs::remove_all(dirs.back());
    WriteResampleShard(dirs.back(), k, 2, k == 0 ? "run a" : "run b", ResampleBlock(m, cal, patch, o));
  }
  auto message = [](const std::vector<fs::path>& shards) {
    try {
      MergeResampleShards(shards);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({dirs[0]}).find("shard(s) 1 missing"), std::string::npos) << message({dirs[0]});
  EXPECT_NE(message({dirs[0], dirs[0]}).find("each shard once"), std::string::npos);
  EXPECT_NE(message(dirs).find("not of one run"), std::string::npos) << message(dirs);

  // A truncated array: the shape is checked before the data is used.
  fs::remove_all(dirs[1]);
  WriteResampleShard(dirs[1], 1, 2, "run a", ResampleBlock(m, cal, patch, o));
  io::WriteNpy(dirs[1] / "radiance.npy", std::vector<int64_t>{1, 8, 8, 3}, std::vector<float>(192, 0.0f));
  EXPECT_NE(message(dirs).find("radiance.npy"), std::string::npos) << message(dirs);
}

// The manifest reader names the file, line and field.
TEST(Shards, ManifestErrorsNameTheField) {
  const std::string good =
      "format: nfp-resample-shard\nversion: 1\nshard: 1\nshards: 2\ngrid: [8, 8, 8, 8]\nchannels: 1\n"
      "uv_begin: 32\nuv_end: 64\nrun: r\nsummary:\n  seconds: 1\n  read_seconds: 0.5\n  covered_cells: 1000\n"
      "  uncovered_cells: 24\n  outside_disk_cells: 1024\n  positions_used: 40\n  saturated_px: 0\n"
      "  calibration_draws: 0\n  threads: 2\n";
  const ResampleShardManifest m = ParseResampleShardManifest(good, "s.yaml");
  EXPECT_EQ(m.block.begin, 32);
  EXPECT_EQ(m.summary.covered_cells, 1000);
  struct Bad {
    std::string from, to, field;
  };
  for (const Bad& b : std::vector<Bad>{{"uv_begin: 32", "uv_begin: 30", "uv_begin"},
                                       {"grid: [8, 8, 8, 8]", "grid: [8, 8, 8, 6]", "grid"},
                                       {"shards: 2", "shards: 100", "shards"},
                                       {"covered_cells: 1000", "covered_cells: 999", "covered_cells"},
                                       {"threads: 2", "threads: 2\n  depth: {layer_m: [0, 1], layer_counts: [1]}", "layer_counts"},
                                       {"run: r", "runs: r", "run"}}) {
    const std::string text = testing::Replace(good, b.from, b.to);
    try {
      ParseResampleShardManifest(text, "s.yaml");
      ADD_FAILURE() << "accepted " << b.to;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("s.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(b.field), std::string::npos) << e.what();
    }
  }
}

// The fuzzer's seeds parse; its regressions (inputs it crashed on, and
// hand-made bad manifests) end in nfp::Error or parse, as the harness
// demands, without aborting.
TEST(Shards, ResampleShardFuzzSeedsAndRegressions) {
  int seeds = 0, regressions = 0;
  for (const auto& e : fs::directory_iterator(fs::path(NFP_SOURCE_DIR) / "fuzz/corpus_resample_shard")) {
    EXPECT_TRUE(fuzz::FuzzResampleShardManifest(ReadFile(e.path(), 1 << 20))) << e.path();
    ++seeds;
  }
  for (const auto& e : fs::directory_iterator(fs::path(NFP_SOURCE_DIR) / "fuzz/regressions_resample_shard")) {
    EXPECT_FALSE(fuzz::FuzzResampleShardManifest(ReadFile(e.path(), 1 << 20))) << e.path();
    ++regressions;
  }
  EXPECT_GE(seeds, 2);
  EXPECT_GE(regressions, 2);
}

}  // namespace
}  // namespace nfp::resample
