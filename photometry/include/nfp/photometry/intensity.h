// Far-field luminous intensity of a luminaire, as the tables of the trade
// (IES LM-63, EULUMDAT) hold it: I(C, gamma) in candela on a C-gamma grid.
//
// Angles follow photometric type C (CIE 121, LM-63): gamma is measured from
// the nadir, C about the nadir axis from the C0 direction, counter-clockwise
// seen from above (looking down the nadir). In the luminaire frame the
// direction of (C, gamma) is
//   d = sin(gamma) (cos(C) c0 + sin(C) c90) + cos(gamma) nadir,
// c90 = c0 x nadir (so with nadir -z and c0 +x, c90 is +y).
//
// The intensity comes from each patch's .wlf without a full decode: the
// codec's (u, v)-mean of every direction cell (codec::SpatialMean), so
// I(d) = W H cos(theta) * mean over the patch of L(u, v, d), summed over the
// luminaire's patches (docs/design.md). Between cell centres the mean is
// interpolated bilinearly in Nusselt coordinates; cells the direction disk's
// rim cuts hold the average over the whole cell with L = 0 outside, so each
// is weighted by its share inside the disk (docs/photometry.md).
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nfp/codec/codec.h"

namespace nfp::photometry {

// Which C planes a table needs. Bilateral: symmetric about the C0-C180
// plane (I(C) = I(360 - C)); quadrilateral: about both the C0-C180 and the
// C90-C270 planes; rotational: the same in every C plane.
enum class Symmetry { kNone, kBilateral, kQuadrilateral, kRotational };
const char* SymmetryName(Symmetry symmetry);  // "none", "bilateral", ...
Symmetry ParseSymmetry(const std::string& name, const std::string& field);

struct PhotometricFrame {
  Eigen::Vector3d nadir = -Eigen::Vector3d::UnitZ();  // gamma = 0
  Eigen::Vector3d c0 = Eigen::Vector3d::UnitX();      // C = 0, gamma = 90
  // Unit nadir and c0, orthogonal (1e-9); throws nfp::Error naming `field`.
  void Validate(const std::string& field = "frame") const;
  Eigen::Vector3d c90() const { return c0.cross(nadir); }
  Eigen::Vector3d Direction(double c_deg, double gamma_deg) const;
};

// The default steps are those commercial near-field exports use (5 degree
// C planes, 2.5 degree gamma); gamma always spans 0 to 180, C 0 to 360.
struct AngleGrid {
  double c_step_deg = 5.0;
  double gamma_step_deg = 2.5;
  // Each step must divide its range (90 for C, so every symmetry's planes
  // lie on the grid; 180 for gamma) into a whole number of steps, and be at
  // least 0.1 degree. Throws nfp::Error naming `field` (e.g. "--angles").
  void Validate(const std::string& field = "angles") const;
};

// An intensity table. c_deg holds the C planes stored for `symmetry`
// (none: 0 to 360 - step; bilateral: 0 to 180; quadrilateral: 0 to 90;
// rotational: 0 alone), gamma_deg 0 to 180, ascending.
struct IntensityTable {
  std::vector<double> c_deg;
  std::vector<double> gamma_deg;
  std::vector<double> candela;  // candela[c * gamma_deg.size() + g]
  Symmetry symmetry = Symmetry::kNone;
  double at(size_t c, size_t g) const { return candela[c * gamma_deg.size() + g]; }
  // Intensity at any (C, gamma), degrees: the stored planes mapped by the
  // symmetry, then bilinear in (C, gamma) as the standard readers do.
  double Interpolate(double c_deg_any, double gamma_deg_any) const;
  double MaxCandela() const;
};

// The full table (no symmetry) of the luminaire made of `patches`, each a
// .wlf whose units are "cd/m^2" with 1 channel (Y) or 3 (linear Rec. 709
// RGB). Throws nfp::Error (field `units` or `channels`, file `names[i]`)
// for anything else, so a table is never in the wrong unit.
IntensityTable FarFieldTable(std::span<const codec::CompressedLightField* const> patches,
                             std::span<const std::string> names, const AngleGrid& grid,
                             const PhotometricFrame& frame);

// The same intensity at one direction of the luminaire frame (unit), cd.
class FarFieldIntensity {
 public:
  FarFieldIntensity(std::span<const codec::CompressedLightField* const> patches,
                    std::span<const std::string> names);
  double At(const Eigen::Vector3d& direction) const;
  // Sum over patches of 4 W H mean(L) of the luminance: the .wlf's flux, lm.
  double flux_lm() const { return flux_lm_; }

 private:
  struct PatchMean {
    Patch patch;
    int nk = 0, nl = 0;
    std::vector<double> luminance;  // (u, v)-mean of Y per direction cell, l * nk + k
    std::vector<double> coverage;   // share of each cell inside the direction disk
  };
  std::vector<PatchMean> patches_;
  double flux_lm_ = 0.0;
};

// The largest symmetry whose mirror images agree with `full` (a table with
// symmetry kNone) within `tolerance`: the RMS over the table of the
// difference between each value and its mirror image(s), relative to the RMS
// of the table. Rotational needs quadrilateral and every C plane within
// tolerance of their mean.
struct SymmetryReport {
  Symmetry symmetry = Symmetry::kNone;
  double bilateral_relative_rms = 0.0;      // I(C) against I(360 - C)
  double quadrilateral_relative_rms = 0.0;  // I(C) against I(180 - C), after bilateral
  double rotational_relative_rms = 0.0;     // every plane against the mean plane
};
SymmetryReport DetectSymmetry(const IntensityTable& full, double tolerance);

// The planes `symmetry` keeps, averaged over their mirror images (so the
// flux is kept). `full` must have symmetry kNone.
IntensityTable ReduceToSymmetry(const IntensityTable& full, Symmetry symmetry);

// Flux of a table, lm: the integral over the sphere of I interpolated as
// Interpolate does (bilinear in C and gamma), with the sin(gamma) weight
// integrated exactly over each gamma interval.
double TableFlux(const IntensityTable& table);

}  // namespace nfp::photometry
