#include "nfp/acquisition/gantry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// Double rounding in a handful of trigonometric evaluations and products, on
// lengths of order 1 m.
constexpr double kPoseTolerance = 1e-12;  // worst case, metres or unitless
// Statistical checks: 5 standard errors, so a correct sampler fails about once
// in 1.7 million runs (and the seeds are fixed, so it never flakes).
constexpr double kStandardErrors = 5.0;

bool Equal(const Pose& a, const Pose& b) {
  return (a.rotation.array() == b.rotation.array()).all() && (a.translation.array() == b.translation.array()).all();
}

TEST(GantryNominal, LuminaireOriginOnTheOpticalAxisAtArmLength) {
  GantryGeometry g;
  g.arm_length_m = 1.25;
  for (double lat = -90; lat <= 90; lat += 15) {
    for (double lon = -180; lon < 360; lon += 37.5) {
      const Pose camera_from_luminaire = NominalCameraFromLuminaire(g, {lat, lon});
      const Eigen::Vector3d p = camera_from_luminaire * Eigen::Vector3d::Zero();
      EXPECT_NEAR(p.x(), 0, kPoseTolerance);
      EXPECT_NEAR(p.y(), 0, kPoseTolerance);
      EXPECT_NEAR(p.z(), g.arm_length_m, kPoseTolerance);
      const Eigen::Matrix3d& r = camera_from_luminaire.rotation;
      EXPECT_NEAR((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, kPoseTolerance);
      EXPECT_NEAR(r.determinant(), 1, kPoseTolerance);
      // Camera x is the elevation axis, horizontal.
      const Eigen::Vector3d x_in_luminaire = r.transpose().col(0);
      EXPECT_NEAR(x_in_luminaire.z(), 0, kPoseTolerance);
      // Roll: image up (-y) towards luminaire +z, away from the poles.
      if (std::abs(lat) < 89) {
        EXPECT_LT((r * Eigen::Vector3d::UnitZ()).y(), 0) << lat << " " << lon;
      }
    }
  }
  // Nadir at longitude 0: looking straight up.
  const Pose nadir = NominalCameraFromLuminaire(g, {-90, 0});
  EXPECT_NEAR((nadir.Inverse() * Eigen::Vector3d::Zero() - Eigen::Vector3d(0, 0, -1.25)).norm(), 0, kPoseTolerance);
  EXPECT_NEAR((nadir.rotation.transpose().col(2) - Eigen::Vector3d::UnitZ()).norm(), 0, kPoseTolerance);
}

TEST(GantryNominal, LooksAtAnOffsetCentre) {
  GantryGeometry g;
  g.arm_length_m = 0.8;
  g.center_in_luminaire_m = {0.1, -0.2, 0.05};
  const Pose pose = NominalCameraFromLuminaire(g, {-30, 200});
  const Eigen::Vector3d p = pose * g.center_in_luminaire_m;
  EXPECT_NEAR((p - Eigen::Vector3d(0, 0, 0.8)).norm(), 0, kPoseTolerance);
}

struct EqualAreaCase {
  Hemisphere hemisphere;
  int count;
};
std::string CaseName(const EqualAreaCase& c) {
  const char* names[] = {"Lower", "Upper", "Full"};
  return names[static_cast<int>(c.hemisphere)] + std::to_string(c.count);
}
class EqualArea : public ::testing::TestWithParam<EqualAreaCase> {};

TEST_P(EqualArea, RingsTileTheDomainWithEqualCells) {
  const auto [hemisphere, count] = GetParam();
  std::vector<EqualAreaRing> rings;
  const auto positions = EqualAreaPositions(hemisphere, count, &rings);
  ASSERT_EQ(static_cast<int>(positions.size()), count);
  const double omega = hemisphere == Hemisphere::kFull ? 4 * std::numbers::pi : 2 * std::numbers::pi;
  const double lat_lo = hemisphere == Hemisphere::kUpper ? 0 : -90;
  const double lat_hi = hemisphere == Hemisphere::kLower ? 0 : 90;
  std::sort(rings.begin(), rings.end(), [](const auto& a, const auto& b) { return a.latitude_lo_deg < b.latitude_lo_deg; });
  // Exact by construction, up to asin/sin round trips.
  constexpr double kCellShareTolerance = 1e-12;  // relative
  constexpr double kBoundaryTolerance_deg = 1e-9;
  int total = 0;
  for (size_t k = 0; k < rings.size(); ++k) {
    const auto& r = rings[k];
    const double solid_angle = 2 * std::numbers::pi *
                               (std::sin(r.latitude_hi_deg * std::numbers::pi / 180) -
                                std::sin(r.latitude_lo_deg * std::numbers::pi / 180));
    EXPECT_NEAR(solid_angle / r.count / (omega / count), 1.0, kCellShareTolerance) << "ring " << k;
    if (k > 0) {
      EXPECT_NEAR(r.latitude_lo_deg, rings[k - 1].latitude_hi_deg, kBoundaryTolerance_deg);
    }
    total += r.count;
  }
  EXPECT_EQ(total, count);
  EXPECT_NEAR(rings.front().latitude_lo_deg, lat_lo, kBoundaryTolerance_deg);
  EXPECT_NEAR(rings.back().latitude_hi_deg, lat_hi, kBoundaryTolerance_deg);
  for (const auto& p : positions) {
    EXPECT_GE(p.latitude_deg, lat_lo - kBoundaryTolerance_deg);
    EXPECT_LE(p.latitude_deg, lat_hi + kBoundaryTolerance_deg);
  }
  // Independent check of the equal-area claim: uniform directions (Marsaglia
  // would do; z uniform and longitude uniform is exact for the sphere) fall in
  // each ring in proportion to its cell count.
  PortableNormal rng(7);
  constexpr int kDraws = 200000;
  std::vector<int> hits(rings.size(), 0);
  for (int i = 0; i < kDraws; ++i) {
    const double s_lo = std::sin(lat_lo * std::numbers::pi / 180), s_hi = std::sin(lat_hi * std::numbers::pi / 180);
    const double lat = std::asin(s_lo + (s_hi - s_lo) * rng.Uniform()) * 180 / std::numbers::pi;
    for (size_t k = 0; k < rings.size(); ++k) {
      if (lat >= rings[k].latitude_lo_deg && lat < rings[k].latitude_hi_deg) {
        ++hits[k];
        break;
      }
    }
  }
  for (size_t k = 0; k < rings.size(); ++k) {
    const double p = static_cast<double>(rings[k].count) / count;
    EXPECT_NEAR(hits[k], kDraws * p, kStandardErrors * std::sqrt(kDraws * p * (1 - p)) + 1) << "ring " << k;
  }
  // Cells are roughly square away from the caps: band height vs cell width.
  for (const auto& r : rings) {
    if (r.count < 3) continue;
    const double height = (r.latitude_hi_deg - r.latitude_lo_deg) * std::numbers::pi / 180;
    const double mid = 0.5 * (r.latitude_hi_deg + r.latitude_lo_deg) * std::numbers::pi / 180;
    const double width = 2 * std::numbers::pi * std::cos(mid) / r.count;
    EXPECT_GT(height / width, 0.4);
    EXPECT_LT(height / width, 2.5);
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, EqualArea,
                         ::testing::Values(EqualAreaCase{Hemisphere::kLower, 80}, EqualAreaCase{Hemisphere::kLower, 20},
                                           EqualAreaCase{Hemisphere::kUpper, 100},
                                           EqualAreaCase{Hemisphere::kFull, 160},
                                           EqualAreaCase{Hemisphere::kLower, 1000}),
                         [](const auto& p) { return CaseName(p.param); });

TEST(EqualAreaCounts, EveryCountIsMetExactly) {
  for (Hemisphere h : {Hemisphere::kLower, Hemisphere::kUpper, Hemisphere::kFull}) {
    for (int count = h == Hemisphere::kFull ? 2 : 1; count <= 400; ++count) {
      std::vector<EqualAreaRing> rings;
      ASSERT_EQ(static_cast<int>(EqualAreaPositions(h, count, &rings).size()), count);
      for (const auto& r : rings) ASSERT_GE(r.count, 1);
    }
  }
  EXPECT_THROW(EqualAreaPositions(Hemisphere::kFull, 1), Error);
  EXPECT_THROW(EqualAreaPositions(Hemisphere::kLower, 0), Error);
}

TEST(LatLon, CountsAndRanges) {
  const auto lower = LatLonPositions(Hemisphere::kLower, 15, 30);
  EXPECT_EQ(lower.size(), 1u + 6 * 12);  // nadir, then rings at -75 .. 0
  for (const auto& p : lower) EXPECT_LE(p.latitude_deg, 0);
  EXPECT_EQ(LatLonPositions(Hemisphere::kFull, 15, 30).size(), 2u + 11 * 12);
  EXPECT_EQ(LatLonPositions(Hemisphere::kUpper, 20, 45).size(), 1u + 4 * 8);  // 70, 50, 30, 10
  EXPECT_THROW(LatLonPositions(Hemisphere::kLower, 0, 30), Error);
  EXPECT_THROW(LatLonPositions(Hemisphere::kLower, 15, std::nan("")), Error);
}

GantryErrorModel TypicalModel() {
  GantryErrorModel m;
  m.azimuth_offset_deg = {0.1, 0.05};
  m.elevation_offset_deg = {-0.05, 0.05};
  m.arm_length_error_m = {0.001, 0.002};
  m.mount_offset_m = {{0.001, 0, -0.002}, 0.003};
  m.mount_tilt_deg = {{0, 0.1, 0}, 0.3};
  m.jitter_deg = {0, 0.01};
  return m;
}

TEST(GantryErrors, ZeroSigmaZeroMeanGivesTrueEqualNominalExactly) {
  GantryGeometry g;
  const auto positions = EqualAreaPositions(Hemisphere::kLower, 80);
  const GantryErrors e = DrawGantryErrors(GantryErrorModel{}, static_cast<int>(positions.size()), 123);
  for (size_t i = 0; i < positions.size(); ++i) {
    EXPECT_TRUE(Equal(TrueCameraFromLuminaire(g, positions[i], e, static_cast<int>(i)),
                      NominalCameraFromLuminaire(g, positions[i])))
        << i;
  }
}

TEST(GantryErrors, SameSeedSamePosesOtherSeedOthers) {
  GantryGeometry g;
  const auto positions = EqualAreaPositions(Hemisphere::kLower, 50);
  const int n = static_cast<int>(positions.size());
  const GantryErrors a = DrawGantryErrors(TypicalModel(), n, 42), b = DrawGantryErrors(TypicalModel(), n, 42);
  const GantryErrors c = DrawGantryErrors(TypicalModel(), n, 43);
  bool any_differs = false;
  for (int i = 0; i < n; ++i) {
    const auto& angle = positions[static_cast<size_t>(i)];
    EXPECT_TRUE(Equal(TrueCameraFromLuminaire(g, angle, a, i), TrueCameraFromLuminaire(g, angle, b, i)));
    any_differs |= !Equal(TrueCameraFromLuminaire(g, angle, a, i), TrueCameraFromLuminaire(g, angle, c, i));
  }
  EXPECT_TRUE(any_differs);
}

void ExpectMeanStd(const std::vector<double>& x, double mean, double sigma, const std::string& what) {
  const double n = static_cast<double>(x.size());
  double s = 0, s2 = 0;
  for (double v : x) s += v;
  const double m = s / n;
  for (double v : x) s2 += (v - m) * (v - m);
  const double sd = std::sqrt(s2 / (n - 1));
  EXPECT_NEAR(m, mean, kStandardErrors * sigma / std::sqrt(n)) << what;
  EXPECT_NEAR(sd, sigma, kStandardErrors * sigma / std::sqrt(2 * n)) << what;  // normal data
}

TEST(GantryErrors, DrawsHaveTheStatedMeanAndSigma) {
  const GantryErrorModel model = TypicalModel();
  constexpr int kRigs = 4000;
  std::vector<double> az, el, arm, off_x, off_z, tilt_y, jitter;
  for (int s = 0; s < kRigs; ++s) {
    const GantryErrors e = DrawGantryErrors(model, 5, static_cast<uint64_t>(s));
    az.push_back(e.azimuth_offset_deg);
    el.push_back(e.elevation_offset_deg);
    arm.push_back(e.arm_length_error_m);
    off_x.push_back(e.mount_offset_m.x());
    off_z.push_back(e.mount_offset_m.z());
    tilt_y.push_back(e.mount_tilt_deg.y());
  }
  const GantryErrors many = DrawGantryErrors(model, 20000, 99);
  for (const auto& j : many.jitter_deg) {
    jitter.push_back(j.x());
    jitter.push_back(j.y());
  }
  ExpectMeanStd(az, 0.1, 0.05, "azimuth offset");
  ExpectMeanStd(el, -0.05, 0.05, "elevation offset");
  ExpectMeanStd(arm, 0.001, 0.002, "arm length");
  ExpectMeanStd(off_x, 0.001, 0.003, "mount offset x");
  ExpectMeanStd(off_z, -0.002, 0.003, "mount offset z");
  ExpectMeanStd(tilt_y, 0.1, 0.3, "mount tilt y");
  ExpectMeanStd(jitter, 0.0, 0.01, "jitter");
  GantryErrorModel bad;
  bad.jitter_deg.sigma = -1;
  EXPECT_THROW(DrawGantryErrors(bad, 1, 0), Error);
}

TEST(GantryErrors, EachErrorActsAsStated) {
  GantryGeometry g;
  const GantryAngles a{-40, 75};
  GantryErrors e;
  e.jitter_deg.assign(1, Eigen::Vector2d::Zero());
  // Arm length: the centre stays on the axis, farther away.
  e.arm_length_error_m = 0.01;
  Eigen::Vector3d p = TrueCameraFromLuminaire(g, a, e, 0) * Eigen::Vector3d::Zero();
  EXPECT_NEAR((p - Eigen::Vector3d(0, 0, 1.01)).norm(), 0, kPoseTolerance);
  // Encoder offsets plus jitter: the nominal pose at the shifted angles.
  e = GantryErrors{};
  e.azimuth_offset_deg = 0.5;
  e.elevation_offset_deg = -0.25;
  e.jitter_deg.assign(1, Eigen::Vector2d(0.125, 0.0625));
  const Pose shifted = NominalCameraFromLuminaire(g, {-40 - 0.25 + 0.0625, 75 + 0.5 + 0.125});
  const Pose got = TrueCameraFromLuminaire(g, a, e, 0);
  EXPECT_NEAR((got.rotation - shifted.rotation).norm(), 0, kPoseTolerance);
  EXPECT_NEAR((got.translation - shifted.translation).norm(), 0, kPoseTolerance);
  // Mount offset: the camera centre moves by the offset in the arm (nominal camera) frame.
  e = GantryErrors{};
  e.jitter_deg.assign(1, Eigen::Vector2d::Zero());
  e.mount_offset_m = {0.003, -0.002, 0.001};
  const Pose nominal = NominalCameraFromLuminaire(g, a);
  const Eigen::Vector3d centre_true = TrueCameraFromLuminaire(g, a, e, 0).Inverse().translation;
  const Eigen::Vector3d centre_nominal = nominal.Inverse().translation;
  EXPECT_NEAR((nominal.rotation * (centre_true - centre_nominal) - e.mount_offset_m).norm(), 0, kPoseTolerance);
  // Mount tilt: the optical axis turns by the tilt angle; the centre stays.
  e = GantryErrors{};
  e.jitter_deg.assign(1, Eigen::Vector2d::Zero());
  e.mount_tilt_deg = {0.3, -0.4, 0};  // 0.5 degrees
  const Pose tilted = TrueCameraFromLuminaire(g, a, e, 0);
  const Eigen::Vector3d axis_true = tilted.rotation.transpose().col(2), axis_nominal = nominal.rotation.transpose().col(2);
  EXPECT_NEAR(std::acos(std::clamp(axis_true.dot(axis_nominal), -1.0, 1.0)) * 180 / std::numbers::pi, 0.5, 1e-9);
  EXPECT_NEAR((tilted.Inverse().translation - centre_nominal).norm(), 0, kPoseTolerance);
}

}  // namespace
}  // namespace nfp::acquisition
