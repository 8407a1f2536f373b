#include "nfp/resample/shard.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "nfp/core/atomic_file.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/npy.h"
#include "nfp/io/yaml.h"

namespace nfp::resample {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "nfp-resample-shard";
// A count read as a YAML number (int64 does not fit YamlMap::Integer): an
// integer in [0, 2^53), where doubles are exact.
constexpr double kMaxCount = 9007199254740992.0;
// The most depth layers a resampling makes (resample.cc's kMaxDepthLayers).
constexpr int kMaxLayers = 256;

int64_t Count(const io::YamlMap& map, const std::string& key) {
  const double x = map.Number(key, 0.0, kMaxCount - 1);
  if (x != std::floor(x)) map.Fail(key, "must be a whole number");
  return static_cast<int64_t>(x);
}

std::vector<int64_t> ArrayShape(const ResampleShardManifest& m, bool per_channel) {
  const int64_t b = m.block.end - m.block.begin;
  if (per_channel) return {m.channels, m.grid.nl(), m.grid.nk(), b};
  return {m.grid.nl(), m.grid.nk(), b};
}

// Calls f(index in the whole grid, index in the block layout) for every
// cell and channel of the block (the whole grid planar by channel).
template <typename F>
void ForBlock(const GridShape& g, int channels, UvBlock block, F&& f) {
  const int64_t spatial = int64_t{g.nu()} * g.nv(), b = block.end - block.begin;
  const int64_t planes = int64_t{g.nk()} * g.nl();
  for (int64_t c = 0; c < channels; ++c) {
    for (int64_t kl = 0; kl < planes; ++kl) {
      const int64_t w = (c * planes + kl) * spatial + block.begin, p = (c * planes + kl) * b;
      for (int64_t i = 0; i < b; ++i) f(static_cast<size_t>(w + i), static_cast<size_t>(p + i));
    }
  }
}

template <typename T>
void Insert(const GridShape& g, int channels, UvBlock block, const std::vector<float>& part, std::vector<T>& whole) {
  ForBlock(g, channels, block, [&](size_t w, size_t p) { whole[w] = static_cast<T>(part[p]); });
}

std::vector<float> ReadArray(const fs::path& file, const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  // The header is under 200 bytes (npy.h); a file much larger than its
  // shape says is refused before anything is allocated.
  io::NpyArray a = io::ReadNpy(file, 12 + static_cast<uint64_t>(io::kMaxNpyHeaderBytes) + static_cast<uint64_t>(n) * 8);
  if (a.shape != shape) {
    std::string want, got;
    for (int64_t s : shape) want += (want.empty() ? "" : ", ") + std::to_string(s);
    for (int64_t s : a.shape) got += (got.empty() ? "" : ", ") + std::to_string(s);
    throw Error({.file = file.string(), .field = "shape", .value = "(" + got + ")",
                 .rule = "must be (" + want + ") for this shard's grid and block"});
  }
  return std::move(a.data);
}

void Emit(YAML::Emitter& out, const char* key, double value) { out << YAML::Key << key << YAML::Value << io::Shortest{value}; }

}  // namespace

UvBlock ShardBlock(const GridShape& grid, int shard, int shards) {
  const int64_t spatial = int64_t{grid.nu()} * grid.nv();
  if (shards < 1 || shard < 0 || shard >= shards || shards > spatial) {
    throw Error({.field = "--shard", .value = std::to_string(shard) + "/" + std::to_string(shards),
                 .rule = "must be K/N with 0 <= K < N <= " + std::to_string(spatial) +
                         " (the grid's Nu x Nv spatial cells, one block each at most)"});
  }
  return {spatial * shard / shards, spatial * (shard + 1) / shards};
}

ResampleShardManifest ParseResampleShardManifest(const std::string& text, const std::string& name) {
  const io::YamlMap top = io::YamlMap::LoadString(text, name);
  if (top.String("format") != kFormat) top.Fail("format", std::string("must be ") + kFormat);
  top.Integer("version", kResampleShardVersion, kResampleShardVersion);
  ResampleShardManifest m;
  m.shards = top.Integer("shards", 1, 1 << 28);
  m.shard = top.Integer("shard", 0, m.shards - 1);
  const std::vector<double> g = top.Numbers("grid", kNumAxes);
  for (int a = 0; a < kNumAxes; ++a) {
    if (!(g[a] >= 1 && g[a] <= (1 << kMaxAxisLog2) && g[a] == std::floor(g[a]))) top.Fail("grid", "must be four whole numbers");
    m.grid.size[a] = static_cast<int>(g[a]);
  }
  try {
    ValidateGridShape(m.grid, "grid");
  } catch (const Error&) {
    top.Fail("grid", "must be powers of two within the grid limits (core/grid.h)");
  }
  m.channels = top.Integer("channels", 1, kMaxChannels);
  if (static_cast<int64_t>(m.shards) > int64_t{m.grid.nu()} * m.grid.nv()) top.Fail("shards", "must be at most Nu x Nv");
  const UvBlock want = ShardBlock(m.grid, m.shard, m.shards);
  m.block = {Count(top, "uv_begin"), Count(top, "uv_end")};
  if (m.block.begin != want.begin || m.block.end != want.end) {
    top.Fail("uv_begin", "the block must be shard " + std::to_string(m.shard) + " of " + std::to_string(m.shards) +
                             "'s: [" + std::to_string(want.begin) + ", " + std::to_string(want.end) + ")");
  }
  m.run = top.String("run");
  const io::YamlMap s = top.Map("summary");
  ResampleSummary& r = m.summary;
  r.seconds = s.Number("seconds", 0.0, 1e12);
  r.read_seconds = s.Number("read_seconds", 0.0, 1e12);
  r.cells = m.grid.samples();
  r.covered_cells = Count(s, "covered_cells");
  r.uncovered_cells = Count(s, "uncovered_cells");
  r.outside_disk_cells = Count(s, "outside_disk_cells");
  const int64_t block_cells = (m.block.end - m.block.begin) * m.grid.nk() * m.grid.nl();
  if (r.covered_cells + r.uncovered_cells + r.outside_disk_cells != block_cells) {
    s.Fail("covered_cells", "covered, uncovered and outside-disk cells must add up to the block's " +
                                std::to_string(block_cells));
  }
  r.positions_used = s.Integer("positions_used", 1, std::numeric_limits<int>::max());
  r.saturated_px = Count(s, "saturated_px");
  r.calibration_draws = s.Integer("calibration_draws", 0, 1000);
  r.threads = s.Integer("threads", 1, 1 << 20);
  if (s.Has("depth")) {
    const io::YamlMap d = s.Map("depth");
    r.depth_layer_m = d.Numbers("layer_m");
    const std::vector<double> counts = d.Numbers("layer_counts");
    if (r.depth_layer_m.size() < 2 || r.depth_layer_m.size() > kMaxLayers) {
      d.Fail("layer_m", "must list 2 to " + std::to_string(kMaxLayers) + " layers");
    }
    if (counts.size() != r.depth_layer_m.size()) d.Fail("layer_counts", "must have one count per layer of layer_m");
    for (double c : counts) {
      if (!(c >= 0 && c < kMaxCount && c == std::floor(c))) d.Fail("layer_counts", "must be whole numbers >= 0");
      r.depth_layer_counts.push_back(static_cast<int64_t>(c));
    }
    r.depth_undecided_pairs = Count(d, "undecided_pairs");
    r.depth_sweep_cameras = d.Integer("sweep_cameras", 0, kMaxDepthSweepCameras);
    r.camera_spacing_deg = d.Number("camera_spacing_deg", 0.0, 180.0);
    r.depth_range_from_data = d.Bool("range_from_data");
    r.depth_aperture = d.Bool("aperture");
    SummarizeDepthCounts(r);
  }
  top.CheckAllKeysUsed();
  return m;
}

void WriteResampleShard(const fs::path& dir, int shard, int shards, const std::string& run,
                        const ResampledBlock& block) {
  ResampleShardManifest m;
  m.grid = block.grid;
  m.channels = block.channels;
  m.block = ShardBlock(m.grid, shard, shards);
  NFP_CHECK(block.uv_begin == m.block.begin && block.uv_end == m.block.end);
  const ResampleSummary& s = block.summary;
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "version" << YAML::Value << kResampleShardVersion;
  out << YAML::Key << "shard" << YAML::Value << shard;
  out << YAML::Key << "shards" << YAML::Value << shards;
  out << YAML::Key << "grid" << YAML::Value << YAML::Flow << std::vector<int>(m.grid.size.begin(), m.grid.size.end());
  out << YAML::Key << "channels" << YAML::Value << m.channels;
  out << YAML::Key << "uv_begin" << YAML::Value << m.block.begin;
  out << YAML::Key << "uv_end" << YAML::Value << m.block.end;
  out << YAML::Key << "run" << YAML::Value << YAML::DoubleQuoted << run;
  out << YAML::Key << "summary" << YAML::Value << YAML::BeginMap;
  Emit(out, "seconds", s.seconds);
  Emit(out, "read_seconds", s.read_seconds);
  out << YAML::Key << "covered_cells" << YAML::Value << s.covered_cells;
  out << YAML::Key << "uncovered_cells" << YAML::Value << s.uncovered_cells;
  out << YAML::Key << "outside_disk_cells" << YAML::Value << s.outside_disk_cells;
  out << YAML::Key << "positions_used" << YAML::Value << s.positions_used;
  out << YAML::Key << "saturated_px" << YAML::Value << s.saturated_px;
  out << YAML::Key << "calibration_draws" << YAML::Value << s.calibration_draws;
  out << YAML::Key << "threads" << YAML::Value << s.threads;
  if (!s.depth_layer_m.empty()) {
    out << YAML::Key << "depth" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "layer_m" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double z : s.depth_layer_m) out << io::Shortest{z};
    out << YAML::EndSeq;
    out << YAML::Key << "layer_counts" << YAML::Value << YAML::Flow << s.depth_layer_counts;
    out << YAML::Key << "undecided_pairs" << YAML::Value << s.depth_undecided_pairs;
    out << YAML::Key << "sweep_cameras" << YAML::Value << s.depth_sweep_cameras;
    Emit(out, "camera_spacing_deg", s.camera_spacing_deg);
    out << YAML::Key << "range_from_data" << YAML::Value << s.depth_range_from_data;
    out << YAML::Key << "aperture" << YAML::Value << s.depth_aperture;
    out << YAML::EndMap;
  }
  out << YAML::EndMap << YAML::EndMap;

  // The block's arrays are already in the files' order (ResampledBlock).
  StagingDirectory staging(dir, "the resample shard");
  const std::vector<int64_t> shape = ArrayShape(m, true), coverage_shape = ArrayShape(m, false);
  io::WriteNpy(staging.path() / "radiance.npy", shape, block.radiance);
  io::WriteNpy(staging.path() / "noise_variance.npy", shape, block.noise_variance);
  io::WriteNpy(staging.path() / "calibration_variance.npy", shape, block.calibration_variance);
  io::WriteNpy(staging.path() / "coverage.npy", coverage_shape,
               std::vector<float>(block.coverage.begin(), block.coverage.end()));
  WriteFileAtomic(staging.path() / kResampleShardFile, std::string(out.c_str()) + "\n");
  staging.Commit();
}

ResampledLightField MergeResampleShards(const std::vector<fs::path>& shards, std::string* run) {
  if (shards.empty()) throw Error({.rule = "no resample shard directories to merge"});
  constexpr uint64_t kMaxManifestBytes = 1 << 20;  // a few hundred bytes and one line per layer
  std::vector<ResampleShardManifest> manifests;
  std::map<int, fs::path> by_index;
  for (const fs::path& dir : shards) {
    const fs::path file = dir / kResampleShardFile;
    manifests.push_back(ParseResampleShardManifest(ReadFile(file, kMaxManifestBytes), file.string()));
    const ResampleShardManifest& m = manifests.back();
    const ResampleShardManifest& first = manifests.front();
    const auto differs = [&](const std::string& what) {
      throw Error({.file = file.string(), .field = what,
                   .rule = "differs from " + (shards.front() / kResampleShardFile).string() +
                           "'s: the shards are not of one run"});
    };
    if (m.shards != first.shards) differs("shards");
    if (m.grid != first.grid) differs("grid");
    if (m.channels != first.channels) differs("channels");
    if (m.run != first.run) differs("run");
    const ResampleSummary &s = m.summary, &f = first.summary;
    if (s.positions_used != f.positions_used) differs("summary.positions_used");
    if (s.saturated_px != f.saturated_px) differs("summary.saturated_px");
    if (s.calibration_draws != f.calibration_draws) differs("summary.calibration_draws");
    if (s.depth_layer_m != f.depth_layer_m || s.depth_sweep_cameras != f.depth_sweep_cameras ||
        s.camera_spacing_deg != f.camera_spacing_deg || s.depth_range_from_data != f.depth_range_from_data ||
        s.depth_aperture != f.depth_aperture) {
      differs("summary.depth");
    }
    const auto [at, fresh] = by_index.emplace(m.shard, dir);
    if (!fresh) {
      throw Error({.file = file.string(), .field = "shard", .value = std::to_string(m.shard),
                   .rule = "is also " + at->second.string() + ": each shard once"});
    }
  }
  const ResampleShardManifest& first = manifests.front();
  if (static_cast<int>(by_index.size()) != first.shards) {
    std::string missing;
    for (int k = 0; k < first.shards; ++k) {
      if (!by_index.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
    }
    throw Error({.file = shards.front().string(), .field = "shards", .value = std::to_string(first.shards),
                 .rule = "the directories do not make a whole grid: shard(s) " + missing + " missing"});
  }

  ResampledLightField out;
  out.radiance = LightField(first.grid, first.channels);
  out.noise_variance = LightField(first.grid, first.channels);
  out.calibration_variance = LightField(first.grid, first.channels);
  out.coverage.assign(static_cast<size_t>(first.grid.samples()), 0);
  ResampleSummary& sum = out.summary;
  sum = first.summary;
  sum.seconds = sum.read_seconds = 0;
  sum.covered_cells = sum.uncovered_cells = sum.outside_disk_cells = 0;
  sum.depth_undecided_pairs = 0;
  std::fill(sum.depth_layer_counts.begin(), sum.depth_layer_counts.end(), 0);
  for (size_t i = 0; i < manifests.size(); ++i) {
    const ResampleShardManifest& m = manifests[i];
    const std::vector<int64_t> shape = ArrayShape(m, true);
    Insert(m.grid, m.channels, m.block, ReadArray(shards[i] / "radiance.npy", shape), out.radiance.data());
    Insert(m.grid, m.channels, m.block, ReadArray(shards[i] / "noise_variance.npy", shape), out.noise_variance.data());
    Insert(m.grid, m.channels, m.block, ReadArray(shards[i] / "calibration_variance.npy", shape),
           out.calibration_variance.data());
    const std::vector<float> x = ReadArray(shards[i] / "coverage.npy", ArrayShape(m, false));
    for (float c : x) {
      if (c != 0.0f && c != 1.0f) {
        throw Error({.file = (shards[i] / "coverage.npy").string(), .rule = "must hold only 0 and 1"});
      }
    }
    Insert(m.grid, 1, m.block, x, out.coverage);
    const ResampleSummary& s = m.summary;
    sum.seconds += s.seconds;
    sum.read_seconds += s.read_seconds;
    sum.covered_cells += s.covered_cells;
    sum.uncovered_cells += s.uncovered_cells;
    sum.outside_disk_cells += s.outside_disk_cells;
    sum.depth_undecided_pairs += s.depth_undecided_pairs;
    for (size_t j = 0; j < s.depth_layer_counts.size(); ++j) sum.depth_layer_counts[j] += s.depth_layer_counts[j];
    if (m.shard == 0) sum.threads = s.threads;
  }
  SummarizeDepthCounts(sum);
  if (run) *run = first.run;
  return out;
}

}  // namespace nfp::resample
