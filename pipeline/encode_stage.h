// The encode stage (docs/pipeline.md, "Stages and outputs"): every patch's
// light field compressed into P.wlf under the configured budget, and the
// far-field files `export:` asks for. Key: the resample stage's key,
// `encode:` (with --budget in place of its budget), `export:`, and with
// `--budget auto` `report.held_out_positions` (auto sizes compression
// against the held-out check's sampling error). Internal to the pipeline
// library.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nfp/pipeline/stage_cache.h"
#include "pipeline/report_build.h"
#include "pipeline/stage_env.h"

namespace nfp::pipeline::internal {

// `budget_overridden`: the command line's --budget replaced the file's
// (config.budget holds it).
StageKey EncodeStageKey(const PipelineConfig& config, bool budget_overridden, const std::string& resample_key);

struct EncodeStageInputs {
  // The predicted sampling error of a patch in units of L (held_out.h),
  // asked for only with `--budget auto`.
  std::function<double(const PatchData&)> sampling_rms;
  bool simulated = false;  // the capture has truth/: said in the far-field files' headers
};

// Encodes and writes every patch's .wlf, filling its `compressed` and
// `encode`, then the far-field files; returns report.json's photometry
// (null when none is asked for).
nlohmann::json RunEncodeStage(const StageEnv& env, const EncodeStageInputs& in, std::vector<PatchData>* patches,
                              StageRun* run);

// A reused stage: the .wlf files and the recorded summaries; returns the
// photometry.
nlohmann::json LoadEncodeStage(const StageEnv& env, const nlohmann::json& summary, std::vector<PatchData>* patches);

}  // namespace nfp::pipeline::internal
