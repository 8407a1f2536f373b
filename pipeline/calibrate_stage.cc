#include "pipeline/calibrate_stage.h"

#include <cmath>
#include <optional>

#include "nfp/calibration/calibrate.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/error.h"
#include "nfp/core/format.h"

namespace nfp::pipeline::internal {
namespace {

using nlohmann::json;

json FiniteOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json OpenCvDefaultJson(const calibration::OpenCvDefaultComparison& o) {
  return {{"text", o.text},
          {"intrinsics", {{"fx", o.opencv_default.fx}, {"fy", o.opencv_default.fy}, {"cx", o.opencv_default.cx},
                          {"cy", o.opencv_default.cy}}},
          {"fx_change_px", o.fx_change_px}, {"cx_change_px", o.cx_change_px}, {"cy_change_px", o.cy_change_px},
          // In the chosen calibration's standard errors; null without a covariance.
          {"fx_change_sigmas", FiniteOrNull(o.fx_change_sigmas)}, {"cx_change_sigmas", FiniteOrNull(o.cx_change_sigmas)},
          {"cy_change_sigmas", FiniteOrNull(o.cy_change_sigmas)}};
}

// Each stated degradation and each dropped view with its code beside its
// words, so that programs test codes and people read the words.
json DegradationsJson(const calibration::CalibrateSummary& s) {
  json out = json::array();
  for (const calibration::Degradation& d : s.degradations) {
    out.push_back({{"code", calibration::DegradationCodeName(d.code)}, {"text", d.text}});
  }
  return out;
}

json DroppedViewsJson(const calibration::CalibrateSummary& s) {
  json out = json::array();
  for (const calibration::ViewOutcome& v : s.views) {
    if (v.used) continue;
    out.push_back({{"image", v.image},
                   {"position", v.position >= 0 ? json(v.position) : json(nullptr)},
                   {"code", calibration::DropCodeName(v.drop)},
                   {"reason", v.reason}});
  }
  return out;
}

}  // namespace

StageKey CalibrateStageKey(const acquisition::CaptureManifest& manifest, const PipelineConfig& config) {
  StageKey key("calibrate");
  key.Add("version", kPipelineVersion);
  key.AddJson("config", config.SectionJson("calibrate"));
  key.AddFile("capture.yaml", manifest.directory / "capture.yaml");
  for (const acquisition::CaptureFrame& f : manifest.intrinsics) key.AddFile(f.file, f.path);
  for (const acquisition::CapturePosition& p : manifest.positions) key.AddFile(p.target.file, p.target.path);
  return key;
}

CalibrateStageOutput RunCalibrateStage(const StageEnv& env, const decltype(StageFunctions::calibrate)& calibrate,
                                       StageRun* run) {
  calibration::CalibrateSummary summary;
  CalibrateStageOutput out;
  out.calibration = calibrate(env.manifest, env.config.MakeDetectOptions(), env.config.MakeCalibrateOptions(), &summary,
                              [&env](const std::string& stage, int done, int total) {
                                env.Progress("calibrate: " + stage, done, total);
                              });
  if (!summary.usable) {
    throw Error({.file = (env.manifest.directory / "capture.yaml").string(), .section = "calibrate",
                 .rule = "the calibration is not usable: " + summary.message});
  }
  out.summary = {{"usable", summary.usable}, {"message", summary.message}, {"seconds", summary.seconds},
                 {"views_used", summary.views_used}, {"views_dropped", summary.views_dropped},
                 {"degradations", DegradationsJson(summary)}, {"dropped_views", DroppedViewsJson(summary)}};
  if (summary.opencv_default.differs) out.summary["opencv_default"] = OpenCvDefaultJson(summary.opencv_default);
  const calibration::Calibration& c = out.calibration;
  calibration::WriteCalibrationYaml(env.dir / "calibration.yaml", c);
  env.log("  " + calibration::LensModelName(c.lens_model) + " lens, " + calibration::RigModelName(c.rig_model) +
          ", residual RMS " + Fixed(c.residual_rms_px, 3) + " px, " + std::to_string(summary.views_used) +
          " views used, " + std::to_string(summary.views_dropped) + " dropped" +
          (summary.message.empty() ? "" : ": " + summary.message));
  if (summary.opencv_default.differs) env.log("  vs OpenCV: " + summary.opencv_default.text);
  run->outputs = {"calibration.yaml"};
  run->summary = out.summary;
  return out;
}

std::optional<CalibrateStageOutput> LoadCalibrateStage(const StageEnv& env, const nlohmann::json& summary) {
  // A record written before the codes were recorded cannot give them.
  if (!summary.contains("degradations") || !summary.contains("dropped_views")) return std::nullopt;
  return CalibrateStageOutput{calibration::ReadCalibrationYaml(env.dir / "calibration.yaml"), summary};
}

}  // namespace nfp::pipeline::internal
