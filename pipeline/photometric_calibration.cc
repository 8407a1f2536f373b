#include "pipeline/photometric_calibration.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "nfp/resample/camera_response.h"
#include "nfp/resample/photometry.h"

namespace nfp::pipeline::internal {
namespace {

nlohmann::json NumberOrNull(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

std::string Fmt(double x, const char* format = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

}  // namespace

nlohmann::json PhotometricCalibrationJson(const acquisition::CaptureManifest& capture,
                                          const acquisition::CameraIntrinsics& camera) {
  using nlohmann::json;
  const resample::Photometry photometry(capture, camera);
  const resample::CameraResponseSummary& s = photometry.response().summary();
  const resample::LinearityCheck lin = resample::CheckLinearity(capture, photometry);
  json ratios = json::array();
  for (double r : lin.ratio) ratios.push_back(NumberOrNull(r));
  std::string verdict = "no bracket of two or more frames: not checked";
  if (lin.pixels > 0) {
    verdict = lin.linear ? "linear within the tolerance"
                         : std::string("NOT linear: the bracket's rates differ by ") +
                               std::to_string(100 * lin.max_departure) + " %" +
                               (s.response_curve ? " even through the stated response curve"
                                                 : "; state the response curve (photometric.response)");
  }
  return {
      {"calibrated", photometry.response().calibrated()},
      {"dark",
       {{"source", s.dark_source},
        {"frames", s.dark_frames},
        {"exposures_s", s.dark_exposures_s},
        {"rms_uncertainty_dn", s.dark_rms_uncertainty_dn},
        {"mean_above_black_dn", s.dark_mean_above_black_dn}}},
      {"flat",
       {{"source", s.flat_source},
        {"rms_uncertainty_rel", s.flat_rms_uncertainty_rel},
        {"rms_departure_from_model_rel", s.flat_rms_departure_rel}}},
      {"response",
       {{"curve", s.response_curve},
        {"linearity",
         {{"positions", lin.positions},
          {"pixels", lin.pixels},
          {"level_fraction", lin.level_fraction},
          {"ratio", ratios},
          {"overall_ratio", NumberOrNull(lin.overall_ratio)},
          {"max_departure", lin.max_departure},
          {"tolerance", resample::kLinearityTolerance},
          {"linear", lin.linear},
          {"verdict", verdict}}}}},
      {"absolute_scale",
       {{"source", s.scale_source},
        {"stated_responsivity", s.stated_responsivity},
        {"responsivity", s.responsivity},
        {"relative_uncertainty", s.responsivity_uncertainty_rel},
        {"reference_statistical_rel", s.reference_statistical_rel}}},
      {"note",
       "the dark's and the flat's uncertainties are in each pixel's variance (the budget's image noise); the "
       "absolute scale's moves every value together and is added to the predicted total, flux and intensity"}};
}

double AbsoluteScaleUncertainty(const nlohmann::json& block) {
  return block.at("absolute_scale").at("relative_uncertainty").get<double>();
}

void AddAbsoluteScaleToFarField(double scale_rel, nlohmann::json* photometry) {
  (*photometry)["scale_relative_uncertainty"] = scale_rel;
  (*photometry)["table_flux_scale_uncertainty_lm"] = scale_rel * photometry->value("table_flux_lm", 0.0);
  (*photometry)["max_candela_scale_uncertainty_cd"] = scale_rel * photometry->value("max_candela", 0.0);
}

std::string PhotometricCalibrationHtml(const nlohmann::json& report) {
  if (!report.contains("photometric_calibration")) return "";
  const nlohmann::json& b = report["photometric_calibration"];
  const nlohmann::json &dark = b["dark"], &flat = b["flat"], &lin = b["response"]["linearity"], &scale = b["absolute_scale"];
  std::string h = "<h2 id=\"photometric-calibration\">Photometric calibration of the camera</h2>\n<table class=\"text\">"
                  "<tr><th>step</th><th>from</th><th>uncertainty</th><th>what it corrects</th></tr>\n";
  h += "<tr><td>dark</td><td>" + Escape(dark.value("source", "")) + " (" + std::to_string(dark.value("frames", 0)) +
       " frames)</td><td>" + Fmt(dark.value("rms_uncertainty_dn", 0.0)) + " DN RMS</td><td>" +
       Fmt(dark.value("mean_above_black_dn", 0.0)) + " DN above black_level_dn on average, longest exposure</td></tr>\n";
  h += "<tr><td>flat</td><td>" + Escape(flat.value("source", "")) + "</td><td>" +
       Fmt(100 * flat.value("rms_uncertainty_rel", 0.0)) + " % RMS</td><td>" +
       Fmt(100 * flat.value("rms_departure_from_model_rel", 0.0)) + " % RMS from the model vignetting</td></tr>\n";
  h += "<tr><td>response</td><td>" + std::string(b["response"].value("curve", false) ? "stated curve" : "linear (no curve)") +
       "</td><td>bracket rate ratio " +
       (lin["overall_ratio"].is_number() ? Fmt(lin["overall_ratio"].get<double>(), "%.5f") : std::string("n/a")) +
       " over " + std::to_string(lin.value("pixels", int64_t{0})) + " pixels</td><td>" +
       Escape(lin.value("verdict", "")) + " (tolerance " + Fmt(100 * lin.value("tolerance", 0.0)) + " %)</td></tr>\n";
  h += "<tr><td>absolute scale</td><td>" + Escape(scale.value("source", "")) + "</td><td>" +
       Fmt(100 * scale.value("relative_uncertainty", 0.0)) + " %</td><td>responsivity " +
       Fmt(scale.value("responsivity", 0.0)) + " e/s per cd/m<sup>2</sup> (stated " +
       Fmt(scale.value("stated_responsivity", 0.0)) + ")</td></tr>\n</table>\n";
  h += "<p>" + Escape(b.value("note", "")) + " (docs/capture-format.md).</p>\n";
  return h;
}

}  // namespace nfp::pipeline::internal
