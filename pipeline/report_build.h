// The report stage's content (docs/pipeline.md, "The report"): report.json
// (the capture, configuration, calibration, held-out check, per patch the
// error budget, flux, rate-distortion and views, the far field) and the
// figures report.html shows, computed from the stages' products, and the
// stage's key. The runner reuses and writes it. Internal to the pipeline library.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/calibration/calibration.h"
#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"
#include "nfp/pipeline/config.h"
#include "nfp/pipeline/report.h"
#include "nfp/pipeline/stage_cache.h"
#include "nfp/resample/resample.h"
#include "pipeline/held_out.h"

namespace nfp::pipeline::internal {

// What the stages made for one patch.
struct PatchData {
  Patch patch;
  resample::ResampledLightField resampled;
  nlohmann::json resample_summary;
  codec::CompressedLightField compressed;
  nlohmann::json encode;  // chosen budget and stats
  LightField true_calibration, nominal_calibration;  // reference stage (empty without)
};

struct ReportInputs {
  const acquisition::CaptureManifest& manifest;
  const PipelineConfig& config;
  const calibration::Calibration& calibration;
  const nlohmann::json& calibrate_summary;        // the calibrate stage's summary
  const acquisition::CameraPosesRecord* truth;    // truth/camera_poses.yaml; null without truth/
  const std::vector<PatchData>& patches;
  const nlohmann::json& photometry;               // the far-field export's summary (null: none)
  // The held-out check, run on the first call if the encode stage did not.
  std::function<const HeldOutResult&()> held_out;
  std::function<void(const std::string&)> log;
  std::filesystem::path dir;                      // receives figures/ (and scratch .figures-work/)
};

struct BuiltReport {
  nlohmann::json report;        // report.json but its stage list
  std::vector<Figure> figures;  // written into dir/figures, in report order
};

BuiltReport BuildReport(const ReportInputs& inputs);

// Whether a report.json holds the codes this version writes beside its
// words (calibration.degradations and dropped_views, held_out.status): one
// written before them is built again.
bool ReportHasCodes(const nlohmann::json& report);

// The report stage's key: every stage's key before it, `report:`, and with
// the truth comparison the truth's light field and noise files.
struct ReportKeyInputs {
  const acquisition::CaptureManifest& manifest;
  const PipelineConfig& config;
  bool with_truth = false;  // truth/ exists and `report.error_budget` is on
  const std::vector<PatchData>& patches;
  std::string calibrate_key, resample_key, encode_key, reference_key;  // reference: "" when it did not run
};
StageKey ReportStageKey(const ReportKeyInputs& inputs);

// The simulator's true light field of a patch and its noise variance.
std::filesystem::path TruthFile(const std::filesystem::path& capture_dir, const std::string& patch);
std::filesystem::path TruthNoiseFile(const std::filesystem::path& capture_dir, const std::string& patch);

}  // namespace nfp::pipeline::internal
