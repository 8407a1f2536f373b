#include "pipeline/resample_stage.h"

#include <algorithm>

#include "nfp/core/error.h"
#include "nfp/core/format.h"
#include "nfp/io/npy.h"
#include "nfp/resample/grid_support.h"

namespace nfp::pipeline::internal {
namespace {

using nlohmann::json;

constexpr const char* kOutputPrefixes[] = {"lightfield_", "noise_variance_", "calibration_variance_", "coverage_"};

LightField CoverageField(const GridShape& grid, const std::vector<uint8_t>& coverage) {
  NFP_CHECK_EQ(static_cast<int64_t>(coverage.size()), grid.samples());
  LightField f(grid, 1);
  for (size_t i = 0; i < coverage.size(); ++i) f.data()[i] = coverage[i] ? 1.0f : 0.0f;
  return f;
}

std::vector<uint8_t> CoverageFromField(const LightField& f) {
  std::vector<uint8_t> out(f.data().size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = f.data()[i] > 0.5f;
  return out;
}

resample::GridSupport SupportFor(const calibration::Calibration& c, const Patch& patch) {
  return resample::SupportedGrid(resample::MeasureCaptureSampling(c, patch), patch);
}

void LogPatch(const StageEnv& env, const std::string& n, const resample::ResampledLightField& r,
              const resample::ResampleOptions& options, const resample::GridSupport& support) {
  const resample::ResampleSummary& s = r.summary;
  env.log("  " + n + ": " + r.radiance.shape().ToString() + ", " + std::to_string(s.covered_cells) +
          " cells covered, " + std::to_string(s.uncovered_cells) + " unseen, " + std::to_string(s.positions_used) +
          " positions, " + Fixed(s.seconds, 2) + " s");
  if (s.depth_layers > 0) {
    env.log("  " + n + ": depth sweep " + std::to_string(s.depth_layers) + " layers to " + Fixed(s.depth_max_m, 3) +
            " m (" + (s.depth_range_from_data ? "range from the images" : "range configured") + "), median depth " +
            Fixed(s.depth_median_m, 3) + " m, " + Percent(s.depth_at_patch_plane) + " at the patch plane, " +
            Percent(s.depth_at_deepest) + " at the deepest layer");
  }
  const std::string finer = resample::FinerThanSupported(options.grid, support);
  env.log("  " + n + ": the capture supports " + support.finest.ToString() + " (" + GridSupportWords(support) + ")" +
          (finer.empty() ? "" : "; the grid is finer than that (" + finer + "): its extra cells are interpolated"));
}

}  // namespace

GridShape AutoGrid(const StageEnv& env, const calibration::Calibration& c, const std::vector<PatchData>& patches) {
  GridShape grid{{1 << kMaxAxisLog2, 1 << kMaxAxisLog2, 1 << kMaxAxisLog2, 1 << kMaxAxisLog2}};
  for (const PatchData& p : patches) {
    const resample::GridSupport s = SupportFor(c, p.patch);
    const GridShape capped = resample::CapGrid(s.finest, env.config.grid_max_cells, p.patch);
    for (size_t a = 0; a < grid.size.size(); ++a) grid.size[a] = std::min(grid.size[a], capped.size[a]);
    env.log("  " + p.patch.name + ": the capture supports " + s.finest.ToString() + " (" + GridSupportWords(s) + ")");
  }
  env.log("  grid: auto chose " + grid.ToString() + " (at most " + std::to_string(env.config.grid_max_cells) +
          " cells)");
  return grid;
}

resample::ResampleOptions ResampleOptionsFor(const PipelineConfig& config, const calibration::Calibration& c) {
  resample::ResampleOptions o = config.MakeResampleOptions();
  if (!c.has_covariance()) o.calibration_draws = 0;  // a calibration taken as given has no spread
  return o;
}

void AddLuminanceFrames(const acquisition::CaptureManifest& manifest, StageKey* key) {
  for (const acquisition::CapturePosition& p : manifest.positions) {
    for (const acquisition::CaptureFrame& f : p.luminance) key->AddFile(f.file, f.path);
  }
  const acquisition::PhotometricCalibrationFrames& ph = manifest.photometric;
  for (const acquisition::CaptureFrame& f : ph.darks) key->AddFile(f.file, f.path);
  if (ph.flat) key->AddFile(ph.flat->frame.file, ph.flat->frame.path);
  if (ph.reference) key->AddFile(ph.reference->frame.file, ph.reference->frame.path);
}

StageKey ResampleStageKey(const acquisition::CaptureManifest& manifest, const PipelineConfig& config,
                          const std::string& calibrate_key) {
  StageKey key("resample");
  key.Add("version", kPipelineVersion);
  key.Add("calibrate", calibrate_key);
  key.AddJson("config", config.SectionJson("resample"));
  AddLuminanceFrames(manifest, &key);
  return key;
}

void RunResampleStage(const StageEnv& env, const decltype(StageFunctions::resample)& resample,
                      const calibration::Calibration& calibration, std::vector<PatchData>* patches, StageRun* run) {
  const resample::ResampleOptions options = ResampleOptionsFor(env.config, calibration);
  if (options.calibration_draws != env.config.calibration_draws) {
    env.log("  the calibration has no covariance: no calibration draws");
  }
  for (PatchData& p : *patches) {
    const std::string& n = p.patch.name;
    p.resampled = resample(env.manifest, calibration, p.patch, options,
                           [&env, &n](const std::string& stage, int64_t done, int64_t total) {
                             env.Progress("resample " + n + ": " + stage, done, total);
                           });
    const resample::ResampleSummary& s = p.resampled.summary;
    p.resample_summary = {{"seconds", s.seconds}, {"read_seconds", s.read_seconds}, {"cells", s.cells},
                          {"covered_cells", s.covered_cells}, {"uncovered_cells", s.uncovered_cells},
                          {"positions_used", s.positions_used}, {"calibration_draws", options.calibration_draws},
                          {"method", resample::MethodName(options.method)}};
    if (s.depth_layers > 0) p.resample_summary["depth"] = DepthSummaryJson(s);
    const resample::GridSupport support = SupportFor(calibration, p.patch);
    p.resample_summary["grid_support"] = GridSupportJson(support, options.grid);
    run->summary[n] = p.resample_summary;
    io::WriteLightFieldNpy(env.dir / ("lightfield_" + n + ".npy"), p.resampled.radiance);
    io::WriteLightFieldNpy(env.dir / ("noise_variance_" + n + ".npy"), p.resampled.noise_variance);
    io::WriteLightFieldNpy(env.dir / ("calibration_variance_" + n + ".npy"), p.resampled.calibration_variance);
    io::WriteLightFieldNpy(env.dir / ("coverage_" + n + ".npy"),
                           CoverageField(p.resampled.radiance.shape(), p.resampled.coverage));
    for (const char* prefix : kOutputPrefixes) run->outputs.push_back(prefix + n + ".npy");
    LogPatch(env, n, p.resampled, options, support);
  }
}

void LoadResampleStage(const StageEnv& env, const nlohmann::json& summary, std::vector<PatchData>* patches) {
  for (PatchData& p : *patches) {
    const std::string& n = p.patch.name;
    p.resampled.radiance = io::ReadLightFieldNpy(env.dir / ("lightfield_" + n + ".npy"));
    p.resampled.noise_variance = io::ReadLightFieldNpy(env.dir / ("noise_variance_" + n + ".npy"));
    p.resampled.calibration_variance = io::ReadLightFieldNpy(env.dir / ("calibration_variance_" + n + ".npy"));
    p.resampled.coverage = CoverageFromField(io::ReadLightFieldNpy(env.dir / ("coverage_" + n + ".npy")));
    p.resample_summary = summary.value(n, json::object());
  }
}

}  // namespace nfp::pipeline::internal
