// Illuminance on receivers near a luminaire, from its light field.
//
// E(X) = sum over patches of the integral over the patch of
// L(P, d) (d . N) (-d . n) / r^2 dA, d = (X - P) / r: every point of every
// patch is seen from X in its own direction, which is what a far-field
// table with the inverse-square law cannot do (near a luminaire it is off by
// tens of percent; docs/photometry.md measures it).
//
// The angular image of each (u, v) cell comes from the tree by the codec's
// breadth-first slice (codec::PositionalSlice, O(pixels) per cell, no dense
// 4D decode); the quadrature takes `subsamples`^2 midpoints in each (u, v)
// cell (nearest cell in (u, v), as the Haar basis is piecewise constant
// there) and the radiance of each direction bilinearly between direction
// cells, rim cells weighted by their share inside the disk (as the far-field
// table does).
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nfp/codec/codec.h"
#include "nfp/photometry/intensity.h"

namespace nfp::photometry {

struct IlluminanceOptions {
  // Midpoints per (u, v) cell and axis. 2: the 1/r^2 and cosine factors are
  // smooth across a cell except on receivers closer than a cell's size.
  int subsamples = 2;
  int threads = 0;  // 0: hardware concurrency
  void Validate() const;  // throws nfp::Error naming the option
};

// A rectangular receiver grid: point (i, j) at
// origin + (i + 1/2) / nx * width_m * u_axis + (j + 1/2) / ny * height_m * v_axis,
// all with normal u_axis x v_axis (unit vectors, orthogonal).
struct ReceiverPlane {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v_axis = Eigen::Vector3d::UnitY();
  double width_m = 1.0, height_m = 1.0;
  int nx = 64, ny = 64;  // 1 to 4096 each
  void Validate(const std::string& field = "--plane") const;
  Eigen::Vector3d normal() const { return u_axis.cross(v_axis); }
  Eigen::Vector3d Point(int i, int j) const;
  std::vector<Eigen::Vector3d> Points() const;  // row-major, j outer
};

class NearFieldIlluminance {
 public:
  // Throws nfp::Error (file names[i]) for a .wlf without cd/m^2 or with
  // other than 1 or 3 channels.
  NearFieldIlluminance(std::span<const codec::CompressedLightField* const> patches,
                       std::span<const std::string> names, const IlluminanceOptions& options = {});
  // lx at x for a receiver facing `normal` (unit).
  double At(const Eigen::Vector3d& x, const Eigen::Vector3d& normal) const;
  std::vector<double> At(std::span<const Eigen::Vector3d> points, const Eigen::Vector3d& normal) const;

 private:
  struct PatchImages {
    Patch patch;
    int nu = 0, nv = 0, nk = 0, nl = 0;
    std::vector<double> luminance;  // per (u, v) cell its nk x nl angular image: ((v * nu + u) * nl + l) * nk + k
    std::vector<double> coverage;   // nk x nl
  };
  std::vector<PatchImages> patches_;
  IlluminanceOptions options_;
};

// The far-field answer: a point source at `centre` with the intensity of
// `intensity` (luminaire frame) and the inverse-square law,
// E = I(d) (-d . n) / r^2, d = (x - centre) / r.
double InverseSquareIlluminance(const FarFieldIntensity& intensity, const Eigen::Vector3d& centre,
                                const Eigen::Vector3d& x, const Eigen::Vector3d& normal);
double InverseSquareIlluminance(const IntensityTable& table, const PhotometricFrame& frame,
                                const Eigen::Vector3d& centre, const Eigen::Vector3d& x, const Eigen::Vector3d& normal);

}  // namespace nfp::photometry
