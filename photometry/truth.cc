#include "nfp/photometry/truth.h"

#include <algorithm>
#include <cmath>

#include "nfp/core/error.h"
#include "nfp/core/grid.h"
#include "parallel.h"

namespace nfp::photometry {
namespace {

double Luminance(const Eigen::Vector3d& rgb) { return nfp::Luminance(rgb.x(), rgb.y(), rgb.z()); }

// Integral over the patches of L(P, d(P)) * weight(P, d) dA, jittered strata.
// `direction_at(P, &d, &w)` gives the direction leaving P and the weight
// (0 to skip).
template <class DirectionAt>
double PatchIntegral(const acquisition::Tracer& tracer, std::span<const Patch> patches, const TruthSampling& s,
                     uint64_t query, DirectionAt&& direction_at) {
  double total = 0.0;
  const int n = s.strata_per_axis;
  for (size_t p = 0; p < patches.size(); ++p) {
    const Patch& patch = patches[p];
    acquisition::Rng rng(s.seed, query, p);
    double sum = 0.0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double u = (i + rng.Uniform()) / n, v = (j + rng.Uniform()) / n;
        const Eigen::Vector3d point = patch.PointAt(u, v);
        Eigen::Vector3d d;
        double w = 0.0;
        direction_at(patch, point, &d, &w);
        if (w <= 0.0) continue;
        double y = 0.0;
        for (int k = 0; k < s.paths_per_point; ++k) y += Luminance(tracer.Radiance({point, -d}, rng, nullptr));
        sum += w * y / s.paths_per_point;
      }
    total += sum * patch.area_m2() / (double(n) * n);
  }
  return total;
}

}  // namespace

void TruthSampling::Validate() const {
  auto fail = [](const char* field, const std::string& value, const char* rule) {
    ErrorInfo info;
    info.field = field;
    info.value = value;
    info.rule = rule;
    throw Error(info);
  };
  if (strata_per_axis < 1 || strata_per_axis > 4096) fail("strata_per_axis", std::to_string(strata_per_axis), "1 to 4096");
  if (paths_per_point < 1 || paths_per_point > 65536) fail("paths_per_point", std::to_string(paths_per_point), "1 to 65536");
  if (threads < 0) fail("threads", std::to_string(threads), "0 (all cores) or more");
  tracer.Validate();
}

std::vector<double> TrueIntensity(const acquisition::Scene& scene, std::span<const Patch> patches,
                                  std::span<const Eigen::Vector3d> directions, const TruthSampling& sampling) {
  sampling.Validate();
  const acquisition::Tracer tracer(scene, sampling.tracer);
  std::vector<double> out(directions.size(), 0.0);
  internal::ParallelFor(directions.size(), sampling.threads, [&](size_t i) {
    const Eigen::Vector3d d = directions[i];
    out[i] = PatchIntegral(tracer, patches, sampling, i, [&](const Patch& patch, const Eigen::Vector3d&,
                                                            Eigen::Vector3d* dir, double* w) {
      *dir = d;
      *w = d.dot(patch.normal);
    });
  });
  return out;
}

double TrueFlux(const acquisition::Scene& scene, std::span<const Patch> patches, const TruthSampling& sampling) {
  sampling.Validate();
  const acquisition::Tracer tracer(scene, sampling.tracer);
  const int n = sampling.strata_per_axis;
  const size_t strata = static_cast<size_t>(n) * n;
  double total = 0.0;
  for (size_t p = 0; p < patches.size(); ++p) {
    const Patch& patch = patches[p];
    // Direction stratum of spatial stratum s: a fixed permutation, so the
    // two grids are paired without correlation between them.
    std::vector<size_t> pairing(strata);
    for (size_t s = 0; s < strata; ++s) pairing[s] = s;
    acquisition::Rng shuffle(sampling.seed, 1u << 30, p);
    for (size_t s = strata; s > 1; --s) std::swap(pairing[s - 1], pairing[shuffle.NextU64() % s]);
    std::vector<double> row(strata, 0.0);
    internal::ParallelFor(strata, sampling.threads, [&](size_t s) {
      acquisition::Rng rng(sampling.seed, s, p);
      const double u = (double(s % n) + rng.Uniform()) / n, v = (double(s / n) + rng.Uniform()) / n;
      const size_t t = pairing[s];
      const double mx = -1.0 + 2.0 * (double(t % n) + rng.Uniform()) / n;
      const double my = -1.0 + 2.0 * (double(t / n) + rng.Uniform()) / n;
      const double r2 = mx * mx + my * my;
      if (r2 >= 1.0) return;
      const Eigen::Vector3d d = mx * patch.tangent + my * patch.bitangent() + std::sqrt(1.0 - r2) * patch.normal;
      double y = 0.0;
      for (int k = 0; k < sampling.paths_per_point; ++k) y += Luminance(tracer.Radiance({patch.PointAt(u, v), -d}, rng, nullptr));
      row[s] = y / sampling.paths_per_point;
    });
    double sum = 0.0;
    for (double y : row) sum += y;
    total += patch.FluxFromSum(sum, double(strata));
  }
  return total;
}

std::vector<double> TrueIlluminance(const acquisition::Scene& scene, std::span<const Patch> patches,
                                    std::span<const Eigen::Vector3d> points, std::span<const Eigen::Vector3d> normals,
                                    const TruthSampling& sampling) {
  sampling.Validate();
  NFP_CHECK_EQ(points.size(), normals.size());
  const acquisition::Tracer tracer(scene, sampling.tracer);
  std::vector<double> out(points.size(), 0.0);
  internal::ParallelFor(points.size(), sampling.threads, [&](size_t i) {
    const Eigen::Vector3d x = points[i], n = normals[i];
    out[i] = PatchIntegral(tracer, patches, sampling, i, [&](const Patch& patch, const Eigen::Vector3d& p,
                                                            Eigen::Vector3d* dir, double* w) {
      const Eigen::Vector3d r = x - p;
      const double r2 = r.squaredNorm();
      *dir = r / std::sqrt(r2);
      const double cos_out = dir->dot(patch.normal), cos_in = -dir->dot(n);
      *w = cos_out > 0.0 && cos_in > 0.0 ? cos_out * cos_in / r2 : 0.0;
    });
  });
  return out;
}

double RelativeRms(std::span<const double> a, std::span<const double> reference) {
  double sq = 0.0, err = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    sq += reference[i] * reference[i];
    err += (a[i] - reference[i]) * (a[i] - reference[i]);
  }
  return sq > 0.0 ? std::sqrt(err / sq) : 0.0;
}

}  // namespace nfp::photometry
