#include "nfp/acquisition/gantry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

[[noreturn]] void Fail(const std::string& field, double value, const std::string& rule) {
  ErrorInfo info;
  info.section = "gantry";
  info.field = field;
  info.value = std::to_string(value);
  info.rule = rule;
  throw Error(info);
}

// luminaire_from_camera of a camera at angles (radians) on an arm of length r.
Pose LuminaireFromArm(const Eigen::Vector3d& center, double r, double lat_rad, double lon_rad) {
  const double cl = std::cos(lat_rad), sl = std::sin(lat_rad), co = std::cos(lon_rad), so = std::sin(lon_rad);
  const Eigen::Vector3d d(cl * co, cl * so, sl);
  const Eigen::Vector3d east(-so, co, 0);
  const Eigen::Vector3d north(-sl * co, -sl * so, cl);
  Pose p;
  p.rotation.col(0) = east;
  p.rotation.col(1) = -north;
  p.rotation.col(2) = -d;
  p.translation = center + r * d;
  return p;
}

std::vector<double> RingLatitudes(double pole_deg, double lat_step_deg) {
  // From the pole towards the equator, inclusive of the equator when on a step.
  std::vector<double> lats;
  const int steps = static_cast<int>(std::floor(90.0 / lat_step_deg + 1e-9));
  const double sign = pole_deg > 0 ? 1 : -1;
  for (int k = 0; k <= steps; ++k) lats.push_back(sign * (90.0 - k * lat_step_deg));
  return lats;
}

void CheckDistribution(const std::string& field, double sigma) {
  if (!std::isfinite(sigma) || sigma < 0) Fail(field + ".sigma", sigma, "must be finite and >= 0");
}

double Draw(PortableNormal& rng, const NormalDistribution& d) { return d.mean + d.sigma * rng.Normal(); }

}  // namespace

namespace {
uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
}  // namespace

PortableNormal::PortableNormal(uint64_t seed, RigStream stream)
    : engine_(SplitMix64(seed + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(stream) + 1))) {}

double PortableNormal::Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double PortableNormal::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - Uniform();  // (0, 1]: log is finite
  const double u2 = Uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

std::vector<GantryAngles> LatLonPositions(Hemisphere hemisphere, double lat_step_deg, double lon_step_deg) {
  if (!(lat_step_deg > 0 && lat_step_deg <= 90)) Fail("lat_step_deg", lat_step_deg, "must be in (0, 90]");
  if (!(lon_step_deg > 0 && lon_step_deg <= 360)) Fail("lon_step_deg", lon_step_deg, "must be in (0, 360]");
  const int per_ring = std::max(1, static_cast<int>(std::lround(360.0 / lon_step_deg)));
  std::vector<double> lats;
  if (hemisphere != Hemisphere::kUpper) lats = RingLatitudes(-90, lat_step_deg);
  if (hemisphere != Hemisphere::kLower) {
    std::vector<double> upper = RingLatitudes(90, lat_step_deg);
    std::reverse(upper.begin(), upper.end());  // from the equator up, after the lower rings
    for (double lat : upper) {
      if (hemisphere == Hemisphere::kFull && std::abs(lat) < 1e-9 && std::abs(lats.back()) < 1e-9) {
        continue;  // the equator once
      }
      lats.push_back(lat);
    }
  }
  std::vector<GantryAngles> out;
  for (double lat : lats) {
    if (std::abs(std::abs(lat) - 90) < 1e-9) {
      out.push_back({lat, 0});
      continue;
    }
    for (int m = 0; m < per_ring; ++m) out.push_back({lat, m * 360.0 / per_ring});
  }
  return out;
}

std::vector<GantryAngles> EqualAreaPositions(Hemisphere hemisphere, int count, std::vector<EqualAreaRing>* rings) {
  const bool full = hemisphere == Hemisphere::kFull;
  if (count < (full ? 2 : 1)) Fail("count", count, full ? "must be >= 2 for the full sphere" : "must be >= 1");
  // Work in z = sin(latitude) measured from the first pole: area between
  // z-levels is 2 pi dz, so equal area means equal steps in z.
  const double z_span = full ? 2.0 : 1.0;  // total 2 pi z_span steradians
  const double cell_z = z_span / count;    // each cell's z extent times its ring's count
  const int caps = full ? 2 : 1;
  std::vector<int> counts;
  if (count <= caps) {
    counts.assign(static_cast<size_t>(count), 1);
  } else {
    // Cap: one cell, z from -1 to -1 + cell_z; colatitude of the cap edge:
    const double cap_colat = std::acos(1.0 - cell_z);
    const double zone_end_colat = full ? std::numbers::pi - cap_colat : std::numbers::pi / 2;
    const double cell_side = std::sqrt(2.0 * std::numbers::pi * cell_z);  // sqrt of a cell's solid angle
    const int bands = std::max(1, static_cast<int>(std::lround((zone_end_colat - cap_colat) / cell_side)));
    const double band_colat = (zone_end_colat - cap_colat) / bands;
    counts.push_back(1);
    double carry = 0;
    int placed = 1;
    const int zone_cells = count - caps;
    for (int k = 0; k < bands; ++k) {
      const double c0 = cap_colat + k * band_colat, c1 = c0 + band_colat;
      const double ideal = (std::cos(c0) - std::cos(c1)) / cell_z + carry;
      int n = static_cast<int>(std::lround(ideal));
      if (k == bands - 1) n = zone_cells - (placed - 1);
      n = std::max(n, 1);
      carry = ideal - n;
      counts.push_back(n);
      placed += n;
    }
    if (full) counts.push_back(1);
    NFP_CHECK_EQ(placed - 1 + caps, count);
  }
  // Latitude from z measured from the first pole (z0 = 0 at the pole).
  const double pole_sign = hemisphere == Hemisphere::kUpper ? 1.0 : -1.0;  // first pole: nadir unless upper
  auto latitude_deg = [&](double z_from_pole) {
    const double s = std::clamp(1.0 - z_from_pole, -1.0, 1.0);  // sin of |lat| measured towards the first pole
    return pole_sign * std::asin(s) / kDegToRad;
  };
  std::vector<GantryAngles> out;
  if (rings) rings->clear();
  int cumulative = 0;
  for (size_t k = 0; k < counts.size(); ++k) {
    const double z0 = cumulative * cell_z, z1 = (cumulative + counts[k]) * cell_z;
    cumulative += counts[k];
    const double lat_mid = latitude_deg(0.5 * (z0 + z1));
    const double la = latitude_deg(z0), lb = latitude_deg(z1);
    if (rings) rings->push_back({std::min(la, lb), std::max(la, lb), counts[k]});
    if (counts[k] == 1 && (k == 0 || k + 1 == counts.size()) && counts.size() > 1) {
      out.push_back({k == 0 ? pole_sign * 90.0 : -pole_sign * 90.0, 0});  // a polar cap
      continue;
    }
    const double offset = (k % 2 == 1) ? 0.5 : 0.0;
    for (int m = 0; m < counts[k]; ++m) out.push_back({lat_mid, (m + offset) * 360.0 / counts[k]});
  }
  return out;
}

std::vector<GantryAngles> GantryPositions(const PositionSpec& spec) {
  if (spec.layout == PositionLayout::kList) {
    if (spec.list.empty()) throw Error({.field = "positions", .rule = "a list of positions must not be empty"});
    return spec.list;
  }
  return spec.layout == PositionLayout::kLatLon ? LatLonPositions(spec.hemisphere, spec.lat_step_deg, spec.lon_step_deg)
                                                : EqualAreaPositions(spec.hemisphere, spec.count);
}

Pose NominalCameraFromLuminaire(const GantryGeometry& geometry, const GantryAngles& angles) {
  return LuminaireFromArm(geometry.center_in_luminaire_m, geometry.arm_length_m, angles.latitude_deg * kDegToRad,
                          angles.longitude_deg * kDegToRad)
      .Inverse();
}

GantryErrors DrawGantryErrors(const GantryErrorModel& model, int positions, uint64_t seed) {
  CheckDistribution("azimuth_offset_deg", model.azimuth_offset_deg.sigma);
  CheckDistribution("elevation_offset_deg", model.elevation_offset_deg.sigma);
  CheckDistribution("arm_length_error_m", model.arm_length_error_m.sigma);
  CheckDistribution("mount_offset_m", model.mount_offset_m.sigma);
  CheckDistribution("mount_tilt_deg", model.mount_tilt_deg.sigma);
  CheckDistribution("jitter_deg", model.jitter_deg.sigma);
  NFP_CHECK_GE(positions, 0);
  PortableNormal rng(seed, RigStream::kGantryErrors);
  GantryErrors e;
  e.azimuth_offset_deg = Draw(rng, model.azimuth_offset_deg);
  e.elevation_offset_deg = Draw(rng, model.elevation_offset_deg);
  e.arm_length_error_m = Draw(rng, model.arm_length_error_m);
  for (int a = 0; a < 3; ++a) e.mount_offset_m[a] = model.mount_offset_m.mean[a] + model.mount_offset_m.sigma * rng.Normal();
  for (int a = 0; a < 3; ++a) e.mount_tilt_deg[a] = model.mount_tilt_deg.mean[a] + model.mount_tilt_deg.sigma * rng.Normal();
  e.jitter_deg.resize(static_cast<size_t>(positions));
  for (auto& j : e.jitter_deg) {
    j.x() = Draw(rng, model.jitter_deg);
    j.y() = Draw(rng, model.jitter_deg);
  }
  return e;
}

Pose TrueCameraFromLuminaire(const GantryGeometry& geometry, const GantryAngles& nominal, const GantryErrors& errors,
                             int index) {
  NFP_CHECK_GE(index, 0);
  NFP_CHECK_LT(static_cast<size_t>(index), errors.jitter_deg.size());
  const Eigen::Vector2d& jitter = errors.jitter_deg[static_cast<size_t>(index)];
  const double lon_deg = nominal.longitude_deg + errors.azimuth_offset_deg + jitter.x();
  const double lat_deg = nominal.latitude_deg + errors.elevation_offset_deg + jitter.y();
  const Pose luminaire_from_arm =
      LuminaireFromArm(geometry.center_in_luminaire_m, geometry.arm_length_m + errors.arm_length_error_m,
                       lat_deg * kDegToRad, lon_deg * kDegToRad);
  const Pose arm_from_camera{Pose::FromRvecTvec(errors.mount_tilt_deg * kDegToRad, Eigen::Vector3d::Zero()).rotation, errors.mount_offset_m};
  return (luminaire_from_arm * arm_from_camera).Inverse();
}

}  // namespace nfp::acquisition
