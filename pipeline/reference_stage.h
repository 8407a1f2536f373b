// The reference stage (docs/pipeline.md, "Stages and outputs"; only with
// truth/ and `report.error_budget`): every patch resampled again with the
// true calibration (truth/camera_poses.yaml) and with the nominal rig, as
// reference/lightfield_P_{true,nominal}_calibration.npy, for the error
// budget's resampling and calibration parts. Key: capture.yaml,
// truth/camera_poses.yaml, the luminance frames, `resample:`. Internal to
// the pipeline library.
#pragma once

#include <vector>

#include "nfp/acquisition/poses_yaml.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/pipeline/stage_cache.h"
#include "pipeline/report_build.h"
#include "pipeline/stage_env.h"

namespace nfp::pipeline::internal {

StageKey ReferenceStageKey(const acquisition::CaptureManifest& manifest, const PipelineConfig& config);

// Resamples every patch with `resample` (StageFunctions::resample) under
// both calibrations, filling each PatchData's `true_calibration` and
// `nominal_calibration`, and writes them.
void RunReferenceStage(const StageEnv& env, const decltype(StageFunctions::resample)& resample,
                       const acquisition::CameraPosesRecord& truth, std::vector<PatchData>* patches, StageRun* run);

// A reused stage: the two .npy files per patch.
void LoadReferenceStage(const StageEnv& env, std::vector<PatchData>* patches);

}  // namespace nfp::pipeline::internal
