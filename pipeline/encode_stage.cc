#include "pipeline/encode_stage.h"

#include <chrono>

#include "nfp/codec/wlf.h"
#include "nfp/core/format.h"
#include "nfp/pipeline/error_budget.h"
#include "pipeline/encode_options.h"
#include "pipeline/far_field.h"

namespace nfp::pipeline::internal {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

bool AutoBudget(const PipelineConfig& config) { return config.budget.kind == BudgetChoice::Kind::kAuto; }

// The measurement's own RMS (noise and calibration), units of L.
double MeasurementRms(const PatchData& p) {
  return Quadrature({RmsOfVariance(p.resampled.noise_variance), RmsOfVariance(p.resampled.calibration_variance)});
}

}  // namespace

StageKey EncodeStageKey(const PipelineConfig& config, bool budget_overridden, const std::string& resample_key) {
  StageKey key("encode");
  key.Add("version", kPipelineVersion);
  key.Add("resample", resample_key);
  json section = config.SectionJson("encode");
  if (budget_overridden) {
    section["budget"] = BudgetKindName(config.budget.kind);
    section["budget_value"] = config.budget.value;
  }
  key.AddJson("config", section);
  key.AddJson("export", config.SectionJson("export"));
  if (AutoBudget(config)) key.Add("held_out_positions", std::to_string(config.held_out_positions));
  return key;
}

nlohmann::json RunEncodeStage(const StageEnv& env, const EncodeStageInputs& in, std::vector<PatchData>* patches,
                              StageRun* run) {
  const PipelineConfig& config = env.config;
  for (PatchData& p : *patches) {
    const Clock::time_point t = Clock::now();
    json chosen;
    const double sampling = AutoBudget(config) ? in.sampling_rms(p) : 0.0;
    const codec::EncodeOptions o = EncodeOptionsFor(config, config.budget, p.patch, MeasurementRms(p), sampling, &chosen);
    p.compressed = codec::CompressedLightField::Encode(p.resampled.radiance, o);
    const std::string file = p.patch.name + ".wlf";
    const uint64_t file_bytes = codec::WriteWlf(env.dir / file, p.compressed, o.zstd_level);
    p.encode = {{"file", file}, {"budget", chosen}, {"stats", StatsJson(p.compressed.stats(), file_bytes)},
                {"seconds", std::chrono::duration<double>(Clock::now() - t).count()}};
    run->summary[p.patch.name] = p.encode;
    run->outputs.push_back(file);
    const codec::EncodeStats& s = p.compressed.stats();
    env.log("  " + file + ": " + std::to_string(file_bytes) + " bytes, " + std::to_string(s.kept_coefficients) +
            " of " + std::to_string(s.coefficients) + " coefficients, equation-5 relative RMS " +
            Percent(s.predicted_relative_rms));
  }
  json photometry = ExportFarField(
      {.config = config, .patches = *patches, .dir = env.dir, .simulated = in.simulated, .log = env.log},
      &run->outputs);
  if (!photometry.is_null()) run->summary["photometry"] = photometry;
  return photometry;
}

nlohmann::json LoadEncodeStage(const StageEnv& env, const nlohmann::json& summary, std::vector<PatchData>* patches) {
  for (PatchData& p : *patches) {
    p.compressed = codec::ReadWlf(env.dir / (p.patch.name + ".wlf"));
    p.encode = summary.value(p.patch.name, json::object());
  }
  return summary.value("photometry", json(nullptr));
}

}  // namespace nfp::pipeline::internal
