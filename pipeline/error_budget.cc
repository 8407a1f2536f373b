#include "nfp/pipeline/error_budget.h"

#include <algorithm>
#include <cmath>

#include "nfp/core/error.h"

namespace nfp::pipeline {

double Quadrature(std::initializer_list<double> parts) {
  double sum = 0;
  for (double p : parts) sum += p * p;
  return std::sqrt(sum);
}

double AutoCompressionRms(double measurement_rms, double total_increase) {
  NFP_CHECK(measurement_rms >= 0 && total_increase > 0);
  return measurement_rms * std::sqrt((1 + total_increase) * (1 + total_increase) - 1);
}

double RmsOfVariance(const LightField& variance) {
  if (variance.data().empty()) return 0;
  double sum = 0;
  for (float v : variance.data()) sum += v;
  return std::sqrt(std::max(0.0, sum / static_cast<double>(variance.data().size())));
}

LightField TruthOnGrid(const LightField& truth, const GridShape& grid, int channels, const std::string& what) {
  const GridShape& t = truth.shape();
  std::array<int, kNumAxes> factor{};
  for (int a = 0; a < kNumAxes; ++a) {
    if (t.size[a] < grid.size[a]) {
      throw Error({.file = what, .field = "grid",
                   .value = grid.ToString(),
                   .rule = "the true light field is " + t.ToString() + ", coarser than the pipeline's grid"});
    }
    factor[a] = t.size[a] / grid.size[a];
  }
  if (!(truth.channels() == channels || (truth.channels() == 3 && channels == 1))) {
    throw Error({.file = what, .value = std::to_string(truth.channels()),
                 .rule = "the true light field has " + std::to_string(truth.channels()) +
                         " channels; the capture has " + std::to_string(channels)});
  }
  LightField out(grid, channels);
  const double inv = 1.0 / (double(factor[0]) * factor[1] * factor[2] * factor[3]);
  for (int c = 0; c < channels; ++c) {
    for (int l = 0; l < t.nl(); ++l) {
      for (int k = 0; k < t.nk(); ++k) {
        for (int v = 0; v < t.nv(); ++v) {
          for (int u = 0; u < t.nu(); ++u) {
            double x;
            if (truth.channels() == channels) {
              x = truth.at(u, v, k, l, c);
            } else {
              x = Luminance(truth.at(u, v, k, l, 0), truth.at(u, v, k, l, 1), truth.at(u, v, k, l, 2));
            }
            out.at(u / factor[0], v / factor[1], k / factor[2], l / factor[3], c) += static_cast<float>(x * inv);
          }
        }
      }
    }
  }
  return out;
}

LightField TruthNoiseOnGrid(const LightField& variance, const GridShape& grid, int channels, const std::string& what) {
  // TruthOnGrid checks the shapes and sums with weight 1/F; it is linear, so
  // the variance is the mean of the per-cell variances over F, that is
  // TruthOnGrid of variance / F. Luminance first, per truth cell.
  const GridShape& t = variance.shape();
  int64_t f = 1;
  for (int a = 0; a < kNumAxes; ++a) f *= std::max(1, t.size[a] / grid.size[a]);  // coarser: TruthOnGrid throws
  LightField per_cell(t, channels);
  const int64_t n = variance.samples();
  for (int c = 0; c < channels; ++c) {
    for (int64_t i = 0; i < n; ++i) {
      double x;
      if (variance.channels() == channels) {
        x = variance.channel(c)[i];
      } else {
        NFP_CHECK(variance.channels() == 3 && channels == 1);
        double sd = 0;
        for (int k = 0; k < 3; ++k) sd += kLuminanceWeights[k] * std::sqrt(std::max(0.0f, variance.channel(k)[i]));
        x = sd * sd;
      }
      per_cell.channel(c)[i] = static_cast<float>(x / double(f));
    }
  }
  return TruthOnGrid(per_cell, grid, channels, what);
}

ErrorMaps MarginalRmsMaps(const LightField& a, const LightField& b) {
  NFP_CHECK(a.shape() == b.shape());
  NFP_CHECK_EQ(a.channels(), b.channels());
  const GridShape& s = a.shape();
  ErrorMaps m{s.nu(), s.nv(), s.nk(), s.nl(), std::vector<double>(size_t(s.nu()) * s.nv()),
              std::vector<double>(size_t(s.nk()) * s.nl())};
  for (int c = 0; c < a.channels(); ++c) {
    for (int l = 0; l < s.nl(); ++l) {
      for (int k = 0; k < s.nk(); ++k) {
        for (int v = 0; v < s.nv(); ++v) {
          for (int u = 0; u < s.nu(); ++u) {
            const double d = double(a.at(u, v, k, l, c)) - b.at(u, v, k, l, c);
            m.uv[size_t(v) * s.nu() + u] += d * d;
            m.kl[size_t(l) * s.nk() + k] += d * d;
          }
        }
      }
    }
  }
  const double per_uv = double(s.nk()) * s.nl() * a.channels();
  const double per_kl = double(s.nu()) * s.nv() * a.channels();
  for (double& x : m.uv) x = std::sqrt(x / per_uv);
  for (double& x : m.kl) x = std::sqrt(x / per_kl);
  return m;
}

nlohmann::json TruthBudget::ToJson() const {
  return {{"truth_rms", truth_rms},
          {"resample_true_calibration", resample_true_calibration},
          {"resample_estimated_calibration", resample_estimated_calibration},
          {"resample_nominal_calibration", resample_nominal_calibration},
          {"calibration_part", calibration_part},
          {"compression_equation5", compression_equation5},
          {"compression_measured", compression_measured},
          {"total_measured", total_measured},
          {"total_predicted", total_predicted},
          {"truth_noise_relative_rms", truth_noise >= 0 ? nlohmann::json(truth_noise) : nlohmann::json(nullptr)}};
}

nlohmann::json PredictedBudget::ToJson() const {
  return {{"data_rms", data_rms},       {"noise", noise}, {"calibration", calibration},
          {"measurement", measurement}, {"sampling", std::isfinite(sampling) ? nlohmann::json(sampling) : nlohmann::json(nullptr)},
          {"compression_equation5", compression_equation5},
          {"absolute_scale", absolute_scale},
          {"total", total}};
}

}  // namespace nfp::pipeline
