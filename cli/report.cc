#include "cli/report.h"

#include <cmath>
#include <string>

#include "nfp/codec/photometry.h"

namespace nfp::cli {
namespace {

std::string QuantizationText(const codec::CompressedLightField& field) {
  double lo = 0, hi = 0;
  bool any = false;
  for (const auto& q : field.quantization())
    for (double s : q.level_step) {
      if (s <= 0) continue;
      lo = any ? std::min(lo, s) : s;
      hi = any ? std::max(hi, s) : s;
      any = true;
    }
  if (!any) return "float32";
  char buf[96];
  std::snprintf(buf, sizeof buf, "integer, steps %.4g to %.4g", lo, hi);
  return buf;
}

}  // namespace

void PrintSummary(const codec::CompressedLightField& field, uint64_t file_bytes, std::FILE* out) {
  const codec::EncodeStats& s = field.stats();
  const codec::Flux flux = codec::TotalFlux(field);
  const char* u = field.units().c_str();
  std::fprintf(out, "  grid          %s, %d channel%s, colour %s, patch %.4g x %.4g m\n",
               field.shape().ToString().c_str(), field.channels(), field.channels() == 1 ? "" : "s",
               codec::ColourModeName(field.colour_mode()), field.patch().width_m, field.patch().height_m);
  std::fprintf(out, "  coefficients  kept %lld of %lld (fraction %.4f; %lld non-zero), %lld nodes in %zu tree%s\n",
               static_cast<long long>(s.kept_coefficients), static_cast<long long>(s.coefficients),
               s.coefficients ? double(s.kept_coefficients) / double(s.coefficients) : 0.0,
               static_cast<long long>(s.nonzero_coefficients), static_cast<long long>(s.nodes),
               field.trees().size(), field.trees().size() == 1 ? "" : "s");
  std::fprintf(out, "  values        %s\n", QuantizationText(field).c_str());
  std::fprintf(out, "  error         RMS %.6g %s, relative %.5f (data RMS %.6g): thresholding %.6g, quantization %.6g\n",
               s.predicted_rms, u, s.predicted_relative_rms, s.data_rms, s.threshold_rms, s.quantization_rms);
  if (file_bytes > 0) {
    const double dense = 4.0 * double(s.coefficients);
    std::fprintf(out, "  file          %llu bytes, %.1f:1 against float32 dense (%.0f bytes)\n",
                 static_cast<unsigned long long>(file_bytes), dense / double(file_bytes), dense);
  }
  if (std::isfinite(flux.luminous_lm)) std::fprintf(out, "  flux          %.6g lm (from the root coefficient)\n", flux.luminous_lm);
}

nlohmann::json SummaryJson(const codec::CompressedLightField& field, uint64_t file_bytes) {
  const codec::EncodeStats& s = field.stats();
  const codec::Flux flux = codec::TotalFlux(field);
  nlohmann::json trees = nlohmann::json::array();
  for (size_t t = 0; t < field.trees().size(); ++t) {
    const auto& tree = field.trees()[t];
    trees.push_back({{"first_channel", field.tree_first_channel(t)},
                     {"channels", tree.channels()},
                     {"nodes", tree.nodes()},
                     {"slots", tree.slots()},
                     {"level_steps", field.quantization()[t].level_step}});
  }
  const Patch& p = field.patch();
  nlohmann::json j = {
      {"grid", {{"nu", field.shape().nu()}, {"nv", field.shape().nv()}, {"nk", field.shape().nk()}, {"nl", field.shape().nl()}}},
      {"channels", field.channels()},
      {"colour", codec::ColourModeName(field.colour_mode())},
      {"units", field.units()},
      {"patch",
       {{"name", p.name},
        {"origin", {p.origin.x(), p.origin.y(), p.origin.z()}},
        {"tangent", {p.tangent.x(), p.tangent.y(), p.tangent.z()}},
        {"normal", {p.normal.x(), p.normal.y(), p.normal.z()}},
        {"width_m", p.width_m},
        {"height_m", p.height_m}}},
      {"coefficients", s.coefficients},
      {"nonzero_coefficients", s.nonzero_coefficients},
      {"kept_coefficients", s.kept_coefficients},
      {"kept_fraction", s.coefficients ? double(s.kept_coefficients) / double(s.coefficients) : 0.0},
      {"nodes", s.nodes},
      {"bytes", file_bytes},
      {"data_rms", s.data_rms},
      {"threshold_rms", s.threshold_rms},
      {"quantization_rms", s.quantization_rms},
      {"predicted_rms", s.predicted_rms},
      {"predicted_relative_rms", s.predicted_relative_rms},
      {"flux", {{"per_channel", std::vector<double>(flux.per_channel.begin(), flux.per_channel.begin() + field.channels())}}},
      {"trees", trees},
  };
  if (std::isfinite(flux.luminous_lm)) j["flux"]["luminous_lm"] = flux.luminous_lm;
  return j;
}

}  // namespace nfp::cli
