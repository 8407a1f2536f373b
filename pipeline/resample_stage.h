// The resample stage (docs/pipeline.md, "Stages and outputs"): every patch's
// light field, its noise and calibration variances and its coverage on the
// configured grid, as lightfield_P.npy, noise_variance_P.npy,
// calibration_variance_P.npy, coverage_P.npy. Key: the calibrate stage's
// key, the luminance and photometric frames, `grid`, `patches`,
// `resample:`. Internal to the pipeline library.
#pragma once

#include <string>
#include <vector>

#include "nfp/calibration/calibration.h"
#include "nfp/pipeline/pipeline.h"
#include "nfp/pipeline/stage_cache.h"
#include "nfp/resample/resample.h"
#include "pipeline/report_build.h"
#include "pipeline/stage_env.h"

namespace nfp::pipeline::internal {

// `grid: auto`: the finest grid every patch supports with calibration `c`,
// each axis capped so the grid has at most `grid_max_cells` cells.
GridShape AutoGrid(const StageEnv& env, const calibration::Calibration& c, const std::vector<PatchData>& patches);

// The resampler's options for calibration `c` (no calibration draws where
// `c` has no covariance); the reference stage and the held-out check use
// them too.
resample::ResampleOptions ResampleOptionsFor(const PipelineConfig& config, const calibration::Calibration& c);

// The luminance frames and the photometric calibration's frames, which
// change every luminance value: part of the resample and reference keys.
void AddLuminanceFrames(const acquisition::CaptureManifest& manifest, StageKey* key);

StageKey ResampleStageKey(const acquisition::CaptureManifest& manifest, const PipelineConfig& config,
                          const std::string& calibrate_key);

// Resamples every patch with `resample` (StageFunctions::resample), filling
// each PatchData's `resampled` and `resample_summary`, and writes the four
// .npy files per patch.
void RunResampleStage(const StageEnv& env, const decltype(StageFunctions::resample)& resample,
                      const calibration::Calibration& calibration, std::vector<PatchData>* patches, StageRun* run);

// A reused stage: the .npy files and the recorded summaries.
void LoadResampleStage(const StageEnv& env, const nlohmann::json& summary, std::vector<PatchData>* patches);

}  // namespace nfp::pipeline::internal
