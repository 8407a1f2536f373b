#include "pipeline/encode_options.h"

#include "nfp/pipeline/error_budget.h"

namespace nfp::pipeline::internal {

using nlohmann::json;

namespace {
// Per-level bits used with a byte or count budget and automatic quantization
// (the automatic step needs an RMS budget to take its share from).
constexpr int kFallbackQuantizationBits = 12;
}  // namespace

codec::EncodeOptions EncodeOptionsFor(const PipelineConfig& config, const BudgetChoice& budget, const Patch& patch,
                                      double measurement_rms, double sampling_rms, json* chosen) {
  codec::EncodeOptions o;
  o.patch = patch;
  o.colour = config.colour;
  o.zstd_level = config.zstd_level;
  using K = BudgetChoice::Kind;
  switch (budget.kind) {
    case K::kAuto: {
      const double total = Quadrature({measurement_rms, sampling_rms});
      const double rms = AutoCompressionRms(total, budget.auto_total_increase);
      o.budget = rms > 0 ? codec::Budget::Rms(rms) : codec::Budget::Lossless();
      *chosen = {{"kind", "auto"}, {"measurement_rms", measurement_rms}, {"sampling_rms", sampling_rms},
                 {"auto_total_increase", budget.auto_total_increase}, {"rms", rms},
                 {"note", rms > 0 ? "compression RMS = sqrt(measurement RMS^2 + sampling RMS^2) * "
                                    "sqrt((1 + increase)^2 - 1)"
                                  : "no measurement uncertainty known: lossless"}};
      break;
    }
    case K::kLossless: o.budget = codec::Budget::Lossless(); *chosen = {{"kind", "lossless"}}; break;
    case K::kRelativeRms: o.budget = codec::Budget::RelativeRms(budget.value); break;
    case K::kRms: o.budget = codec::Budget::Rms(budget.value); break;
    case K::kBytes: o.budget = codec::Budget::Bytes(static_cast<int64_t>(budget.value)); break;
    case K::kCount: o.budget = codec::Budget::KeepCount(static_cast<int64_t>(budget.value)); break;
  }
  if (budget.kind != K::kAuto && budget.kind != K::kLossless) {
    *chosen = {{"kind", BudgetKindName(budget.kind)}, {"value", budget.value}};
  }
  const bool rms_budget = o.budget.kind == codec::Budget::Kind::kRms || o.budget.kind == codec::Budget::Kind::kRelativeRms;
  switch (config.quantization.kind) {
    case QuantizationChoice::Kind::kNone: o.quantization.kind = codec::Quantization::Kind::kNone; break;
    case QuantizationChoice::Kind::kBits:
      o.quantization.kind = codec::Quantization::Kind::kBitsPerLevel;
      o.quantization.bits = config.quantization.bits;
      break;
    case QuantizationChoice::Kind::kStep:
      o.quantization.kind = codec::Quantization::Kind::kStep;
      o.quantization.step = config.quantization.step;
      break;
    case QuantizationChoice::Kind::kAuto:
      if (rms_budget) {
        o.quantization.kind = codec::Quantization::Kind::kAutoStep;
        o.quantization.error_share = config.quantization.error_share;
      } else if (o.budget.kind == codec::Budget::Kind::kLossless) {
        o.quantization.kind = codec::Quantization::Kind::kNone;
      } else {
        o.quantization.kind = codec::Quantization::Kind::kBitsPerLevel;
        o.quantization.bits = kFallbackQuantizationBits;
      }
      break;
  }
  (*chosen)["quantization"] = o.quantization.kind == codec::Quantization::Kind::kNone ? "none"
                              : o.quantization.kind == codec::Quantization::Kind::kAutoStep ? "auto_step"
                              : o.quantization.kind == codec::Quantization::Kind::kStep ? "step"
                                                                                        : "bits_per_level";
  return o;
}

json StatsJson(const codec::EncodeStats& s, uint64_t file_bytes) {
  return {{"coefficients", s.coefficients},
          {"nonzero_coefficients", s.nonzero_coefficients},
          {"kept_coefficients", s.kept_coefficients},
          {"kept_fraction", s.coefficients ? double(s.kept_coefficients) / double(s.coefficients) : 0.0},
          {"nodes", s.nodes},
          {"data_rms", s.data_rms},
          {"threshold_rms", s.threshold_rms},
          {"quantization_rms", s.quantization_rms},
          {"predicted_rms", s.predicted_rms},
          {"predicted_relative_rms", s.predicted_relative_rms},
          {"file_bytes", file_bytes}};
}

}  // namespace nfp::pipeline::internal
