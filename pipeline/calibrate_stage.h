// The calibrate stage (docs/pipeline.md, "Stages and outputs"): detection
// and calibration of the capture's intrinsics and target views into
// calibration.yaml. Key: capture.yaml, every intrinsics and target frame,
// `calibrate:`. Internal to the pipeline library.
#pragma once

#include <optional>

#include <nlohmann/json.hpp>

#include "nfp/calibration/calibration.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/pipeline/stage_cache.h"
#include "pipeline/stage_env.h"

namespace nfp::pipeline::internal {

StageKey CalibrateStageKey(const acquisition::CaptureManifest& manifest, const PipelineConfig& config);

struct CalibrateStageOutput {
  calibration::Calibration calibration;
  // usable, message, degradations (codes beside words), dropped views,
  // opencv_default: what report.json's calibration shows of the stage.
  nlohmann::json summary;
};

// Calibrates with `calibrate` (StageFunctions::calibrate) and writes
// calibration.yaml; throws nfp::Error naming capture.yaml when the
// calibration is not usable.
CalibrateStageOutput RunCalibrateStage(const StageEnv& env, const decltype(StageFunctions::calibrate)& calibrate,
                                       StageRun* run);

// A reused stage: calibration.yaml and the recorded summary; nullopt for a
// record that lacks what this version's summary holds (run it again).
std::optional<CalibrateStageOutput> LoadCalibrateStage(const StageEnv& env, const nlohmann::json& summary);

}  // namespace nfp::pipeline::internal
