// Reference patches and the Nusselt direction map (docs/design.md).
//
// A patch is a rectangle in the luminaire (world) frame, metres: origin O,
// unit tangent T (u axis), unit normal N (the side light leaves from),
// bitangent B = N x T (v axis), size W x H. A direction d with d . N > 0 has
// direction cosines mu_x = d . T, mu_y = d . B and Nusselt coordinates
// kappa = (mu_x + 1) / 2, lambda = (mu_y + 1) / 2.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace nfp {

struct Patch {
  std::string name = "patch";
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double width_m = 1.0;
  double height_m = 1.0;

  Eigen::Vector3d bitangent() const { return normal.cross(tangent); }
  double area_m2() const { return width_m * height_m; }
  // The flux leaving the patch, Phi = 4 W H * mean of L over [0, 1]^4 (the
  // Nusselt map's 4, docs/design.md): lm when L is luminance in cd/m^2.
  double FluxFromMean(double mean_radiance) const { return 4.0 * area_m2() * mean_radiance; }
  // The same from the sum of L over `cells` equal cells.
  double FluxFromSum(double sum, double cells) const { return FluxFromMean(sum) / cells; }
  // P(u, v) = O + u W T + v H B, u, v in [0, 1].
  Eigen::Vector3d PointAt(double u, double v) const {
    return origin + u * width_m * tangent + v * height_m * bitangent();
  }
};

// Throws nfp::Error naming `field` unless every number is finite, T and N are
// unit (1e-9) and orthogonal (1e-9), and W, H are positive.
void ValidatePatch(const Patch& patch, const std::string& field = "patch");

// Nusselt coordinates of the cell centre (k + 1/2) / Nk etc.; mu = 2 kappa - 1.
inline double MuFromKappa(double kappa) { return 2.0 * kappa - 1.0; }
inline double KappaFromMu(double mu) { return 0.5 * (mu + 1.0); }

// cos(theta) = sqrt(1 - mu_x^2 - mu_y^2) for (kappa, lambda) inside the
// direction disk, 0 outside it.
double CosThetaAt(double kappa, double lambda);

// World direction for Nusselt (kappa, lambda) inside the disk.
Eigen::Vector3d DirectionAt(const Patch& patch, double kappa, double lambda);

// Fraction of the cell [k0, k1] x [l0, l1] (Nusselt coordinates) that lies
// inside the direction disk, by stratified sampling with n x n points.
double DiskCoverage(double k0, double k1, double l0, double l1, int n = 16);

}  // namespace nfp
