// Light fields with closed-form photometry for the photometry tests, and
// what their ray-file tests share: scratch directories, whole-file reads
// and the chi-square test of a sampler.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::photometry::testing {

// The opening of the lamp scene: 0.6 m x 0.3 m, normal down, T = +x, B = -y.
inline Patch OpeningPatch() {
  Patch p;
  p.name = "opening";
  p.origin = {-0.3, 0.15, 0.0};
  p.tangent = Eigen::Vector3d::UnitX();
  p.normal = -Eigen::Vector3d::UnitZ();
  p.width_m = 0.6;
  p.height_m = 0.3;
  return p;
}

// One channel of luminance L(u, v, mu_x, mu_y) at each cell centre, times
// the cell's share inside the direction disk (the box filter of a field
// that is 0 outside it, to the accuracy of a cell-centre rule). Encoded
// losslessly.
inline codec::CompressedLightField EncodeField(const GridShape& shape, const Patch& patch,
                                               const std::function<double(double, double, double, double)>& radiance) {
  LightField field(shape, 1);
  for (int l = 0; l < shape.nl(); ++l)
    for (int k = 0; k < shape.nk(); ++k) {
      // 256^2 points: a different, finer rule than the exporter's 64^2.
      const double share = DiskCoverage(double(k) / shape.nk(), double(k + 1) / shape.nk(), double(l) / shape.nl(),
                                        double(l + 1) / shape.nl(), 256);
      const double mx = MuFromKappa((k + 0.5) / shape.nk()), my = MuFromKappa((l + 0.5) / shape.nl());
      for (int v = 0; v < shape.nv(); ++v)
        for (int u = 0; u < shape.nu(); ++u)
          field.at(u, v, k, l) = static_cast<float>(
              share * radiance((u + 0.5) / shape.nu(), (v + 0.5) / shape.nv(), mx, my));
    }
  codec::EncodeOptions options;
  options.patch = patch;
  options.units = "cd/m^2";
  return codec::CompressedLightField::Encode(field, options);
}

// A smooth, strongly non-uniform field: brighter towards +u, towards
// mu_x > 0 and near the normal.
inline double SmoothRadiance(double u, double v, double mx, double my) {
  return 1000.0 * (0.2 + u) * (1.0 + 0.3 * v) * (1.0 + 0.8 * mx) * std::max(0.0, 1.0 - mx * mx - my * my + 0.1 * my);
}

// A scratch directory of this process (two build trees may test at once).
inline std::filesystem::path TempDir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / (std::string(name) + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

// Every ray a reader (Tm25Reader, ZemaxSourceReader) has left, in chunks of `chunk`.
template <typename Reader>
std::vector<float> ReadAllRays(Reader& reader, size_t chunk) {
  std::vector<float> all, part;
  while (reader.Read(chunk, &part)) all.insert(all.end(), part.begin(), part.end());
  return all;
}

// Upper limit of a chi-square statistic with `dof` degrees of freedom that
// a correct sampler exceeds with probability 1e-6 (Wilson-Hilferty: the
// cube root of chi2 / dof is nearly normal; z = 4.75 is the normal's 1e-6
// tail). A fixed seed makes each test deterministic; a wrong distribution
// of even 1 % per cell over a thousand cells of 500 rays would exceed it.
inline double ChiSquareLimit(double dof) {
  constexpr double kZ = 4.75;
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + kZ * std::sqrt(a), 3);
}

// Chi-square of counts against expected counts, pooling cells expected
// below 5 (the classic validity rule) into one; returns {statistic, dof}.
inline std::pair<double, double> ChiSquare(const std::vector<double>& observed, const std::vector<double>& expected) {
  double chi2 = 0.0, pooled_obs = 0.0, pooled_exp = 0.0;
  int bins = 0;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] < 5.0) {
      pooled_obs += observed[i];
      pooled_exp += expected[i];
      continue;
    }
    chi2 += std::pow(observed[i] - expected[i], 2) / expected[i];
    ++bins;
  }
  if (pooled_exp > 0.0) {
    chi2 += std::pow(pooled_obs - pooled_exp, 2) / pooled_exp;
    ++bins;
  }
  return {chi2, bins - 1.0};
}

}  // namespace nfp::photometry::testing
