// nfp resample: a capture directory and a calibration in, the light field of
// one reference patch out, with its variance and coverage beside it.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>
#include <vector>

#include "cli/capture_args.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/npy.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/resample/grid_support.h"
#include "nfp/resample/resample.h"
#include "nfp/resample/shard.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

struct ResampleArgs {
  std::string capture;
  std::string calibration;
  std::string output;
  std::string method = "interpolate";
  std::string grid = "32,32,32,32";
  std::string patch;
  int subsamples = 2;
  std::string triangulation = "angular";
  double depth_max_m = 0.0;
  int spatial_subsamples = 0;
  int grazing_subsamples = resample::kDefaultGrazingSubsamples;
  bool depth_open = false;
  bool depth_no_fill = false;
  int depth_layers = 64;
  double depth_layer_px = resample::kDefaultLayerParallaxPx;
  int depth_cameras = 0;
  int draws = 0;
  uint64_t seed = 1;
  int threads = 0;
  bool read_only = false;
  std::string json;
  std::string shard;  // "K/N": this process's block of N (resample/shard.h)
};

fs::path Beside(const fs::path& output, const std::string& suffix) {
  return output.parent_path() / (output.stem().string() + suffix + ".npy");
}

// What the outputs and the printed summary need beside the light field:
// from the capture and options in one process, from the shards' run text
// after a merge (so both print and write the same).
struct RunFacts {
  std::string method;
  bool depth_fill = true;
  size_t positions = 0;         // in the manifest
  nlohmann::json grid_support;  // pipeline::GridSupportJson
  std::string supports;         // the printed "supports" line's text
};

nlohmann::json FactsJson(const RunFacts& f) {
  return {{"method", f.method}, {"depth_fill", f.depth_fill}, {"positions", f.positions},
          {"grid_support", f.grid_support}, {"supports", f.supports}};
}

void WriteAndReport(const fs::path& out, const resample::ResampledLightField& r, const RunFacts& f,
                    const std::string& json) {
  const GridShape& grid = r.radiance.shape();
  io::WriteLightFieldNpy(out, r.radiance);
  LightField total = r.noise_variance;
  for (size_t i = 0; i < total.data().size(); ++i) total.data()[i] += r.calibration_variance.data()[i];
  io::WriteLightFieldNpy(Beside(out, "_variance"), total);
  io::WriteLightFieldNpy(Beside(out, "_noise_variance"), r.noise_variance);
  io::WriteLightFieldNpy(Beside(out, "_calibration_variance"), r.calibration_variance);
  LightField coverage(grid, 1);
  for (size_t i = 0; i < r.coverage.size(); ++i) coverage.data()[i] = r.coverage[i];
  io::WriteLightFieldNpy(Beside(out, "_coverage"), coverage);
  const resample::ResampleSummary& s = r.summary;
  const double inside = static_cast<double>(s.covered_cells + s.uncovered_cells);
  std::printf("  positions     %d used of %zu\n", s.positions_used, f.positions);
  std::printf("  cells         %lld: %lld covered (%.1f %% of the disk), %lld uncovered (flagged, zero), %lld outside the disk\n",
              static_cast<long long>(s.cells), static_cast<long long>(s.covered_cells),
              inside > 0 ? 100.0 * static_cast<double>(s.covered_cells) / inside : 0.0,
              static_cast<long long>(s.uncovered_cells), static_cast<long long>(s.outside_disk_cells));
  std::printf("  saturated     %lld pixel-channels with no usable exposure\n", static_cast<long long>(s.saturated_px));
  if (s.calibration_draws > 0) std::printf("  calibration   %d draws from the covariance\n", s.calibration_draws);
  if (s.depth_layers > 0) {
    std::printf("  depth         %d layers to %.3f m (%s, first step %.4f m), %d cameras per sweep (cameras %.1f deg apart); median chosen %.3f m, %.1f %% at the patch plane, %.1f %% at the deepest, %.1f %% undecided (%s); %s\n",
                s.depth_layers, s.depth_max_m, s.depth_range_from_data ? "range from the images" : "range given",
                s.depth_step_m, s.depth_sweep_cameras, s.camera_spacing_deg, s.depth_median_m, 100 * s.depth_at_patch_plane, 100 * s.depth_at_deepest,
                100 * s.depth_undecided, f.depth_fill ? "filled from the nearest decided direction" : "at the patch plane",
                s.depth_aperture ? "the patch an aperture (views from outside it left out)" : "an open patch (every view counts)");
  }
  std::printf("  supports      %s\n", f.supports.c_str());
  std::printf("  time          %.3f s (reading images %.3f s), %d threads\n", s.seconds, s.read_seconds, s.threads);
  std::printf("  wrote         %s and its _variance, _noise_variance, _calibration_variance, _coverage .npy\n",
              out.string().c_str());
  if (!json.empty()) {
    const nlohmann::json j = {{"method", f.method},
                              {"grid", grid.ToString()},
                              {"seconds", s.seconds},
                              {"read_seconds", s.read_seconds},
                              {"cells", s.cells},
                              {"covered_cells", s.covered_cells},
                              {"uncovered_cells", s.uncovered_cells},
                              {"outside_disk_cells", s.outside_disk_cells},
                              {"positions_used", s.positions_used},
                              {"saturated_px", s.saturated_px},
                              {"threads", s.threads},
                              {"depth", pipeline::DepthSummaryJson(s)},
                              {"grid_support", f.grid_support}};
    WriteFileAtomic(json, j.dump(2) + "\n");
  }
}

int RunResample(const ResampleArgs& a) {
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(a.capture);
  const calibration::Calibration cal = LoadCalibration(a.calibration, m);
  if (a.read_only) {
    const double seconds = resample::ReadAllPositions(m, cal);
    std::printf("read      %zu positions in %.3f s\n", m.positions.size(), seconds);
    if (!a.json.empty()) {
      WriteFileAtomic(a.json, nlohmann::json{{"read_only", true}, {"seconds", seconds}}.dump(2) + "\n");
    }
    return 0;
  }
  if (a.output.empty()) throw Error({.field = "-o", .rule = "an output .npy (a shard directory with --shard) is required"});
  const Patch& patch = a.patch.empty() ? m.patches.at(0) : m.FindPatch(a.patch);
  resample::ResampleOptions options;
  options.method = resample::ParseMethod(a.method);
  options.grid = ParseGrid(a.grid);
  options.subsamples_per_axis = a.subsamples;
  options.angular_triangulation = a.triangulation == "angular";
  options.depth_max_m = a.depth_max_m;
  options.spatial_subsamples_per_axis = a.spatial_subsamples;
  options.grazing_subsamples_per_axis = a.grazing_subsamples;
  options.depth_aperture = !a.depth_open;
  options.depth_fill = !a.depth_no_fill;
  options.depth_max_layers = a.depth_layers;
  options.depth_layer_parallax_px = a.depth_layer_px;
  options.depth_sweep_cameras = a.depth_cameras;
  options.calibration_draws = a.draws;
  options.seed = a.seed;
  options.threads = a.threads;
  int shard = 0, shards = 1;
  if (!a.shard.empty()) {
    std::tie(shard, shards) = ParseShard(a.shard);
    const resample::UvBlock block = resample::ShardBlock(options.grid, shard, shards);
    options.uv_begin = block.begin;
    options.uv_end = block.end;
  }
  options.Validate();
  std::printf("resample  %s, patch %s, %s, grid %s, %d^4 sub-samples per cell\n", a.capture.c_str(), patch.name.c_str(),
              a.method.c_str(), options.grid.ToString().c_str(), a.subsamples);
  const resample::GridSupport support =
      resample::SupportedGrid(resample::MeasureCaptureSampling(cal, patch), patch);
  const std::string finer = resample::FinerThanSupported(options.grid, support);
  RunFacts facts{.method = a.method,
                 .depth_fill = options.depth_fill,
                 .positions = m.positions.size(),
                 .grid_support = pipeline::GridSupportJson(support, options.grid),
                 .supports = support.finest.ToString() + " (" + pipeline::GridSupportWords(support) + ")" +
                             (finer.empty() ? "" : "; finer than that here: " + finer)};
  StagedProgress progress;
  if (a.shard.empty()) {
    const resample::ResampledLightField r = resample::Resample(m, cal, patch, options, std::ref(progress));
    progress.Finish();
    WriteAndReport(fs::path(a.output), r, facts, a.json);
    return 0;
  }
  // A shard holds its block's outputs only (ResampleBlock).
  const resample::ResampledBlock r = resample::ResampleBlock(m, cal, patch, options, std::ref(progress));
  progress.Finish();
  // Everything a shard's result depends on, which every shard of a run must
  // share: the inputs (by path: the array tasks of a run see the same
  // files), the options (not the threads: results do not depend on them).
  const nlohmann::json run = {{"capture", a.capture},           {"calibration", a.calibration},
                              {"patch", patch.name},            {"grid", options.grid.ToString()},
                              {"subsamples", a.subsamples},     {"spatial_subsamples", a.spatial_subsamples},
                              {"grazing_subsamples", a.grazing_subsamples},
                              {"triangulation", a.triangulation}, {"depth_max_m", a.depth_max_m},
                              {"depth_open", a.depth_open},     {"depth_no_fill", a.depth_no_fill},
                              {"depth_layers", a.depth_layers}, {"depth_layer_px", a.depth_layer_px},
                              {"depth_cameras", a.depth_cameras},
                              {"draws", a.draws},               {"seed", a.seed},
                              {"facts", FactsJson(facts)}};
  resample::WriteResampleShard(a.output, shard, shards, run.dump(), r);
  const resample::ResampleSummary& s = r.summary;
  std::printf("  shard         %d of %d: spatial cells [%lld, %lld) of %d, %lld covered; merge the %d shards with nfp merge-shards\n",
              shard, shards, static_cast<long long>(options.uv_begin), static_cast<long long>(options.uv_end),
              options.grid.nu() * options.grid.nv(), static_cast<long long>(s.covered_cells), shards);
  std::printf("  time          %.3f s (reading images %.3f s), %d threads\n", s.seconds, s.read_seconds, s.threads);
  std::printf("  wrote         %s\n", a.output.c_str());
  return 0;
}

}  // namespace

void SetupResample(CLI::App& app, Run& run) {
  auto a = std::make_shared<ResampleArgs>();
  app.add_option("capture", a->capture, "capture directory (with capture.yaml)")->required();
  app.add_option("--calibration", a->calibration,
                 "calibration.yaml, or 'truth' (a simulated capture's truth/camera_poses.yaml: evaluation only) "
                 "or 'nominal' (the manifest's nominal camera and gantry poses: the uncalibrated baseline)")
      ->required();
  app.add_option("-o,--output", a->output, "light field .npy; <stem>_variance.npy (noise + calibration), "
                                           "_noise_variance, _calibration_variance and _coverage (0/1) beside it");
  app.add_option("--method", a->method,
                 "nearest, interpolate (at the patch plane), splat, or depth (interpolation at the depth the images agree on)")
      ->capture_default_str();
  app.add_option("--depth-max", a->depth_max_m, "depth: the sweep's deepest layer behind the patch, metres (0: from the images)")
      ->capture_default_str()->check(CLI::Range(0.0, 999.0));
  app.add_flag("--depth-no-fill", a->depth_no_fill,
               "depth: a (point, direction) no two cameras decide keeps the patch plane instead of its nearest decided direction's depth");
  app.add_flag("--depth-open", a->depth_open,
               "depth: the patch is not an aperture (an open source above it): views of points behind it from outside it count");
  app.add_option("--depth-cameras", a->depth_cameras,
                 "depth: cameras whose agreement decides a depth, 3 to 8 (0: automatic, 6)")
      ->capture_default_str()->check(CLI::Range(0, 8));
  app.add_option("--depth-layers", a->depth_layers, "depth: at most this many layers")
      ->capture_default_str()->check(CLI::Range(2, 256));
  app.add_option("--depth-layer-px", a->depth_layer_px,
                 "depth: the layers' spacing, pixels of parallax between neighbouring cameras on the normal (cos 75 deg: one pixel at 75 deg)")
      ->capture_default_str()->check(CLI::Range(resample::kMinLayerParallaxPx, resample::kMaxLayerParallaxPx));
  app.add_option("--grid", a->grid, "N or Nu,Nv,Nk,Nl (powers of two)")->capture_default_str();
  app.add_option("--subsamples", a->subsamples, "stratified sub-samples per cell and axis")
      ->capture_default_str()->check(CLI::Range(1, 8));
  app.add_option("--spatial-subsamples", a->spatial_subsamples, "spatial sub-samples per cell and axis (0: as --subsamples)")
      ->capture_default_str()->check(CLI::Range(0, 8));
  app.add_option("--grazing-subsamples", a->grazing_subsamples,
                 "at most this many direction sub-samples per axis in cells that span more angle than on the normal "
                 "(as many as --subsamples: the same count everywhere)")
      ->capture_default_str()->check(CLI::Range(1, 8));
  app.add_option("--triangulation", a->triangulation,
                 "camera directions triangulated in angular (azimuthal equidistant) coordinates or in mu (the old way, for comparison)")
      ->capture_default_str()->check(CLI::IsMember({"angular", "mu"}));
  app.add_option("--patch", a->patch, "reference patch name (default: the manifest's first)");
  app.add_option("--calibration-draws", a->draws, "re-resamplings under calibrations drawn from the covariance")
      ->capture_default_str()->check(CLI::Range(0, 1000));
  app.add_option("--seed", a->seed, "seed of the calibration draws")->capture_default_str();
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_flag("--read-only", a->read_only, "only read and convert the images (the benchmark's baseline)");
  app.add_option("--json", a->json, "also write the summary as JSON to this file");
  app.add_option("--shard", a->shard,
                 "K/N: only block K of N of the grid's spatial cells, into the shard directory -o; nfp merge-shards "
                 "makes the light field one process makes, bit for bit (not with splat)");
  app.callback([&run, a] { run = [a] { return RunResample(*a); }; });
}

int MergeResampleShards(const std::vector<std::string>& shards, const std::string& output, const std::string& json) {
  const std::vector<fs::path> dirs(shards.begin(), shards.end());
  std::string run_text;
  const resample::ResampledLightField r = resample::MergeResampleShards(dirs, &run_text);
  const nlohmann::json run = nlohmann::json::parse(run_text, nullptr, false);
  if (run.is_discarded() || !run.contains("facts") || !run.contains("capture")) {
    throw Error({.file = (dirs.front() / resample::kResampleShardFile).string(), .field = "run",
                 .rule = "must be the JSON nfp resample --shard writes"});
  }
  const nlohmann::json& f = run["facts"];
  RunFacts facts;
  try {
    facts = {.method = f.at("method").get<std::string>(),
             .depth_fill = f.at("depth_fill").get<bool>(),
             .positions = f.at("positions").get<size_t>(),
             .grid_support = f.at("grid_support"),
             .supports = f.at("supports").get<std::string>()};
  } catch (const nlohmann::json::exception& e) {
    throw Error({.file = (dirs.front() / resample::kResampleShardFile).string(), .field = "run.facts", .rule = e.what()});
  }
  std::printf("merged    %zu resample shards of %s, %s, grid %s\n", dirs.size(), run["capture"].dump().c_str(),
              facts.method.c_str(), r.radiance.shape().ToString().c_str());
  WriteAndReport(fs::path(output), r, facts, json);
  return 0;
}

}  // namespace nfp::cli
