// The held-out check of nfp process (docs/pipeline.md, "The held-out
// check"): for a few used positions in front of a patch, the capture is
// resampled without that position (the cells its view reads alone), its view
// rendered from that field and compared with its own radiance image; the pooled
// residual, scaled by the spacing ratio, is the predicted budget's sampling
// part. Internal to the pipeline library.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibration.h"
#include "nfp/codec/codec.h"
#include "nfp/pipeline/config.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/pipeline/report.h"
#include "nfp/resample/resample.h"

namespace nfp::pipeline::internal {

// A patch and its light field resampled with every used position.
struct HeldOutPatch {
  Patch patch;
  const resample::ResampledLightField& resampled;
};

struct HeldOutInputs {
  const acquisition::CaptureManifest& manifest;
  const calibration::Calibration& calibration;  // every position's pose; `used` marks those resampled
  std::vector<HeldOutPatch> patches;
  const PipelineConfig& config;
  // The run's resample stage (StageFunctions::resample).
  decltype(StageFunctions::resample) resample;
  std::function<void(const std::string&)> log;
  ProcessProgress progress;
};

struct HeldOutResult {
  nlohmann::json report;          // report.json's held_out
  std::optional<Figure> figure;   // the first held-out view: observed | predicted | difference
};

// Runs the check; `work` receives its scratch picture.
HeldOutResult RunHeldOutCheck(const HeldOutInputs& inputs, const std::filesystem::path& work);

}  // namespace nfp::pipeline::internal
