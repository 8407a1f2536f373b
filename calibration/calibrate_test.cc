// The solver on synthetic observations: the default rig's true camera and
// poses, board corners projected through them, seeded Gaussian noise of known
// sigma. No rendering: detection is tested on its own (detect_test.cc) and
// end to end in calibrate_capture_test.cc.
#include "nfp/calibration/calibrate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "nfp/acquisition/rig.h"
#include "nfp/core/error.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;
using acquisition::CameraIntrinsics;
using acquisition::Pose;

// The issue's accuracy targets (simulated captures with known noise).
constexpr double kFocalRelTolerance = 5e-4;      // |f - f_true| / f_true
constexpr double kPrincipalPointTolerancePx = 0.3;
constexpr double kRotationToleranceDeg = 0.02;   // worst position
constexpr double kTranslationToleranceMm = 0.5;  // worst position, at 1 m
// Residual sigma against the injected noise (relative): mrcal's standard.
constexpr double kSigmaRelTolerance = 0.10;
// Predicted against Monte Carlo standard deviations (relative): the issue's
// 20 %. With 40 draws a sample standard deviation is itself uncertain by
// 1 / sqrt(2 * 39) = 11 %, so 20 % is 1.8 of those.
constexpr double kMonteCarloRelTolerance = 0.20;
constexpr int kMonteCarloDraws = 40;
// Views steeper than this are what detection would drop (DetectOptions'
// max_board_tilt_deg); the synthetic views mark them unusable the same way.
constexpr double kDetectMaxTiltDeg = 75;

struct Synthetic {
  acquisition::RigSpec rig;
  acquisition::RigRealisation real;
  acquisition::CaptureManifest capture;
  std::vector<ViewObservations> views;
};

acquisition::RigSpec DefaultRig() { return acquisition::LoadRigSpec(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml"); }

// The manifest a capture of `rig` would have (no files).
acquisition::CaptureManifest ManifestOf(const acquisition::RigSpec& rig, const acquisition::RigRealisation& real) {
  acquisition::CaptureManifest m;
  m.gantry = rig.gantry;
  m.nominal_camera = rig.camera;
  m.board = rig.board;
  m.luminaire_from_board = rig.luminaire_from_board;
  for (size_t i = 0; i < real.angles.size(); ++i) {
    acquisition::CapturePosition p;
    p.index = static_cast<int>(i);
    p.nominal_angles = real.angles[i];
    m.positions.push_back(p);
  }
  return m;
}

// Board corners through `camera` from `camera_from_board`, plus N(0, sigma)
// noise on each coordinate; corners outside the image are not seen.
ViewObservations Observe(const CameraIntrinsics& camera, const acquisition::CalibrationBoard& board,
                         const Pose& camera_from_board, double sigma_px, acquisition::PortableNormal& rng) {
  ViewObservations v;
  v.width_px = camera.width_px;
  v.height_px = camera.height_px;
  const auto& corners = board.corners_in_board();
  for (size_t k = 0; k < corners.size(); ++k) {
    const Eigen::Vector3d p = camera_from_board * corners[k];
    if (p.z() <= 0) continue;
    const Eigen::Vector2d px = camera.Project(p) + sigma_px * Eigen::Vector2d(rng.Normal(), rng.Normal());
    if (px.x() < 0 || px.y() < 0 || px.x() > camera.width_px - 1 || px.y() > camera.height_px - 1) continue;
    v.ids.push_back(static_cast<int>(k));
    v.pixels.push_back(px);
  }
  const double tilt_deg = std::acos(std::abs(camera_from_board.rotation(2, 2))) * 180 / std::numbers::pi;
  v.usable = v.ids.size() >= 12 && tilt_deg <= kDetectMaxTiltDeg;
  if (!v.usable) v.reason = "synthetic: " + std::to_string(v.ids.size()) + " corners, tilt " + std::to_string(tilt_deg);
  return v;
}

// Observations of `rig` (positions limited to `max_positions` evenly
// spread, 0: all) with noise `sigma_px` drawn from `seed`.
Synthetic Make(const acquisition::RigSpec& rig, double sigma_px, uint64_t seed, int max_positions = 0) {
  Synthetic s;
  s.rig = rig;
  s.real = acquisition::RealiseRig(rig);
  if (max_positions > 0 && max_positions < static_cast<int>(s.real.angles.size())) {
    acquisition::RigRealisation cut = s.real;
    cut.angles.clear();
    cut.true_camera_from_luminaire.clear();
    cut.nominal_camera_from_luminaire.clear();
    const size_t n = s.real.angles.size();
    for (int i = 0; i < max_positions; ++i) {
      const size_t j = static_cast<size_t>(i) * n / static_cast<size_t>(max_positions);
      cut.angles.push_back(s.real.angles[j]);
      cut.true_camera_from_luminaire.push_back(s.real.true_camera_from_luminaire[j]);
      cut.nominal_camera_from_luminaire.push_back(s.real.nominal_camera_from_luminaire[j]);
    }
    s.real = cut;
  }
  s.capture = ManifestOf(rig, s.real);
  acquisition::PortableNormal rng(seed);
  const std::vector<Pose> intrinsics = acquisition::IntrinsicsViewPoses(rig);
  for (size_t i = 0; i < intrinsics.size(); ++i) {
    ViewObservations v = Observe(s.real.true_camera, rig.board, intrinsics[i], sigma_px, rng);
    v.image = "intrinsics/" + std::to_string(i) + ".png";
    v.kind = ViewKind::kIntrinsics;
    s.views.push_back(v);
  }
  const Pose board_in_luminaire = rig.luminaire_from_board;
  for (size_t i = 0; i < s.real.angles.size(); ++i) {
    ViewObservations v =
        Observe(s.real.true_camera, rig.board, s.real.true_camera_from_luminaire[i] * board_in_luminaire, sigma_px, rng);
    v.image = "positions/" + std::to_string(i) + "/target.png";
    v.kind = ViewKind::kPosition;
    v.position = static_cast<int>(i);
    s.views.push_back(v);
  }
  return s;
}

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.rotation * b.rotation.transpose()).angle() * 180 / std::numbers::pi;
}

struct PoseErrors {
  double rotation_deg = 0, translation_mm = 0;
  int used = 0;
};
PoseErrors WorstPoseErrors(const Calibration& c, const Synthetic& s) {
  PoseErrors e;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    if (!c.positions[i].used) continue;
    ++e.used;
    e.rotation_deg = std::max(e.rotation_deg, RotationErrorDeg(c.positions[i].camera_from_luminaire, s.real.true_camera_from_luminaire[i]));
    e.translation_mm = std::max(e.translation_mm, 1000 * (c.positions[i].camera_from_luminaire.translation -
                                                          s.real.true_camera_from_luminaire[i].translation).norm());
  }
  return e;
}

void ExpectIntrinsicsNear(const CameraIntrinsics& got, const CameraIntrinsics& truth) {
  EXPECT_LT(std::abs(got.fx / truth.fx - 1), kFocalRelTolerance) << got.fx << " vs " << truth.fx;
  EXPECT_LT(std::abs(got.fy / truth.fy - 1), kFocalRelTolerance) << got.fy << " vs " << truth.fy;
  EXPECT_LT(std::abs(got.cx - truth.cx), kPrincipalPointTolerancePx) << got.cx << " vs " << truth.cx;
  EXPECT_LT(std::abs(got.cy - truth.cy), kPrincipalPointTolerancePx) << got.cy << " vs " << truth.cy;
}

TEST(Calibrate, DefaultRigMeetsTheIssueTolerancesAndPicksTheTrueLensModel) {
  const double kNoisePx = getenv("NOISE") ? atof(getenv("NOISE")) : 0.1;
  const Synthetic s = Make(DefaultRig(), kNoisePx, 1);
  CalibrateOptions o;
  if (getenv("RIG")) o.rig = ParseRigModel(getenv("RIG"));
  if (getenv("LENS")) o.lens = ParseLensModel(getenv("LENS"));
  o.threads = 2;
  CalibrateSummary summary;
  const Calibration c = Calibrate(s.views, &s.capture, s.rig.board, o, &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  for (const ModelScore& m : c.ladder) {
    std::printf("  %-10s %-18s train %.4f held-out %.4f sig %.2f %s %.2f s\n", LensModelName(m.lens).c_str(),
                RigModelName(m.rig).c_str(), m.train_rms_px, m.holdout_rms_px, m.max_significance, m.verdict.c_str(), m.seconds);
  }
  std::printf("  %s\n  %s\n  %.2f s, %d solves, projection %.4f px, ray %.4f mm\n", c.choice.c_str(), summary.message.c_str(),
              summary.seconds, summary.solves, c.projection_sigma_px, c.ray_sigma_mm);
  for (size_t i = 0; i < c.global_names.size(); ++i) {
    std::printf("  sigma %s = %.3g\n", c.global_names[i].c_str(),
                std::sqrt(c.global_covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i))));
  }
  // The true lens has k1 k2 p1 p2 and nothing else.
  EXPECT_EQ(c.lens_model, LensModel::kK1K2P) << c.choice;
  ExpectIntrinsicsNear(c.camera, s.real.true_camera);
  EXPECT_NEAR(c.residual_sigma_px / kNoisePx, 1, kSigmaRelTolerance);
  const PoseErrors e = WorstPoseErrors(c, s);
  EXPECT_GT(e.used, 60);
  {
    double r2 = 0, t2 = 0;
    int n = 0;
    for (size_t i = 0; i < c.positions.size(); ++i) {
      if (!c.positions[i].used) continue;
      r2 += std::pow(RotationErrorDeg(c.positions[i].camera_from_luminaire, s.real.true_camera_from_luminaire[i]), 2);
      t2 += std::pow(1000 * (c.positions[i].camera_from_luminaire.translation - s.real.true_camera_from_luminaire[i].translation).norm(), 2);
      ++n;
    }
    std::printf("  pose errors: worst %.4f deg %.4f mm, RMS %.4f deg %.4f mm over %d; cx err %.3f cy err %.3f fx err %.2e\n", e.rotation_deg,
                e.translation_mm, std::sqrt(r2 / n), std::sqrt(t2 / n), n, c.camera.cx - s.real.true_camera.cx,
                c.camera.cy - s.real.true_camera.cy, c.camera.fx / s.real.true_camera.fx - 1);
  }
  EXPECT_LT(e.rotation_deg, kRotationToleranceDeg);
  EXPECT_LT(e.translation_mm, kTranslationToleranceMm);
  EXPECT_TRUE(c.has_covariance());
  EXPECT_GT(c.projection_sigma_px, 0);
  EXPECT_GT(c.ray_sigma_mm, 0);
}

}  // namespace
}  // namespace nfp::calibration
