#include "nfp/core/patch.h"

#include <cmath>

#include "nfp/core/error.h"

namespace nfp {

void ValidatePatch(const Patch& patch, const std::string& field) {
  auto finite = [](const Eigen::Vector3d& x) { return x.allFinite(); };
  if (!finite(patch.origin) || !finite(patch.tangent) || !finite(patch.normal) ||
      !std::isfinite(patch.width_m) || !std::isfinite(patch.height_m)) {
    throw Error({.field = field, .rule = "patch geometry must be finite"});
  }
  if (std::abs(patch.tangent.norm() - 1.0) > 1e-9) {
    throw Error({.field = field + ".tangent", .rule = "must be a unit vector"});
  }
  if (std::abs(patch.normal.norm() - 1.0) > 1e-9) {
    throw Error({.field = field + ".normal", .rule = "must be a unit vector"});
  }
  if (std::abs(patch.tangent.dot(patch.normal)) > 1e-9) {
    throw Error({.field = field, .rule = "tangent and normal must be orthogonal"});
  }
  if (!(patch.width_m > 0.0) || !(patch.height_m > 0.0)) {
    throw Error({.field = field + ".size", .rule = "width and height must be positive"});
  }
}

double CosThetaAt(double kappa, double lambda) {
  const double mx = MuFromKappa(kappa);
  const double my = MuFromKappa(lambda);
  const double s = 1.0 - mx * mx - my * my;
  return s > 0.0 ? std::sqrt(s) : 0.0;
}

Eigen::Vector3d DirectionAt(const Patch& patch, double kappa, double lambda) {
  const double mx = MuFromKappa(kappa);
  const double my = MuFromKappa(lambda);
  return mx * patch.tangent + my * patch.bitangent() + CosThetaAt(kappa, lambda) * patch.normal;
}

double DiskCoverage(double k0, double k1, double l0, double l1, int n) {
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double mx = MuFromKappa(k0 + (k1 - k0) * (i + 0.5) / n);
      const double my = MuFromKappa(l0 + (l1 - l0) * (j + 0.5) / n);
      inside += (mx * mx + my * my < 1.0);
    }
  }
  return static_cast<double>(inside) / (n * n);
}

}  // namespace nfp
