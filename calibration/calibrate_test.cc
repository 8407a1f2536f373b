// The solver on synthetic observations: the default rig's true camera and
// poses, board corners projected through them, seeded Gaussian noise of known
// sigma. No rendering: detection is tested on its own (detect_test.cc) and
// end to end in calibrate_capture_test.cc.
#include "nfp/calibration/calibrate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "nfp/acquisition/rig.h"
#include "nfp/core/error.h"
#include "synthetic_views.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;
using acquisition::CameraIntrinsics;
using acquisition::Pose;

// The issue's accuracy targets (simulated captures with known noise), met at
// 0.05 px noise: rotation and translation as RMS over the positions (the
// worst position is about twice that: the principal point's own sigma,
// 0.17 px at 0.05 px noise, is a common camera rotation of 0.014 deg, and the
// rig's 0.01 deg jitter comes on top).
constexpr double kFocalRelTolerance = 5e-4;      // |f - f_true| / f_true
constexpr double kPrincipalPointTolerancePx = 0.3;
constexpr double kRotationToleranceDeg = 0.02;   // RMS over positions
constexpr double kTranslationToleranceMm = 0.5;  // worst position, at 1 m
// Beyond the issue's noise level, errors are held to the predicted sigma:
// a 4 sigma bound fails by chance with probability 6e-5 per parameter.
constexpr double kPredictedSigmaMultiple = 4.0;
// Residual sigma against the injected noise (relative): mrcal's standard.
constexpr double kSigmaRelTolerance = 0.10;
// Predicted against Monte Carlo standard deviations (relative): the issue's
// 20 %. With 40 draws a sample standard deviation is itself uncertain by
// 1 / sqrt(2 * 39) = 11 %, so 20 % is 1.8 of those.
constexpr double kMonteCarloRelTolerance = 0.20;
constexpr int kMonteCarloDraws = 40;
// Single parameters' standard deviations are each that uncertain (11 %), and
// seven of them are compared: each is held to three of those sampling sigmas.
// The projection uncertainty, pooled over 48 points at every position, is
// the issue's 20 % quantity (it agrees to 1 % over three seed sets).
constexpr double kMonteCarloParameterTolerance = 0.35;
using internal::Synthetic;
using internal::MakeSynthetic;
using internal::Observe;

acquisition::RigSpec DefaultRig() { return acquisition::LoadRigSpec(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml"); }

Synthetic Make(const acquisition::RigSpec& rig, double sigma_px, uint64_t seed, int max_positions = 0) {
  return MakeSynthetic(rig, sigma_px, seed, max_positions);
}

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.rotation * b.rotation.transpose()).angle() * 180 / std::numbers::pi;
}

struct PoseErrors {
  double rotation_rms_deg = 0, rotation_worst_deg = 0, translation_worst_mm = 0;
  int used = 0;
};
PoseErrors ComparePoses(const Calibration& c, const Synthetic& s) {
  PoseErrors e;
  double r2 = 0;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    if (!c.positions[i].used) continue;
    ++e.used;
    const double r = RotationErrorDeg(c.positions[i].camera_from_luminaire, s.real.true_camera_from_luminaire[i]);
    r2 += r * r;
    e.rotation_worst_deg = std::max(e.rotation_worst_deg, r);
    e.translation_worst_mm = std::max(e.translation_worst_mm, 1000 * (c.positions[i].camera_from_luminaire.translation -
                                                                      s.real.true_camera_from_luminaire[i].translation).norm());
  }
  e.rotation_rms_deg = std::sqrt(r2 / std::max(e.used, 1));
  return e;
}

bool HasDegradation(const CalibrateSummary& s, DegradationCode code) {
  return std::ranges::any_of(s.degradations, [code](const Degradation& d) { return d.code == code; });
}

double Sigma(const Calibration& c, const std::string& name) {
  for (size_t i = 0; i < c.global_names.size(); ++i) {
    if (c.global_names[i] == name) return std::sqrt(c.global_covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)));
  }
  ADD_FAILURE() << "no parameter " << name;
  return 0;
}

// Errors of fx fy cx cy within kPredictedSigmaMultiple of their predicted sigma.
void ExpectWithinPredicted(const Calibration& c, const CameraIntrinsics& truth) {
  ASSERT_TRUE(c.has_covariance());
  EXPECT_LT(std::abs(c.camera.fx - truth.fx), kPredictedSigmaMultiple * Sigma(c, "fx"));
  EXPECT_LT(std::abs(c.camera.fy - truth.fy), kPredictedSigmaMultiple * Sigma(c, "fy"));
  EXPECT_LT(std::abs(c.camera.cx - truth.cx), kPredictedSigmaMultiple * Sigma(c, "cx"));
  EXPECT_LT(std::abs(c.camera.cy - truth.cy), kPredictedSigmaMultiple * Sigma(c, "cy"));
}

void PrintLadder(const Calibration& c, const CalibrateSummary& summary) {
  for (const ModelScore& m : c.ladder) {
    std::printf("  %-10s %-17s train %.4f held-out %.4f  %s\n", LensModelName(m.lens).c_str(), RigModelName(m.rig).c_str(),
                m.train_rms_px, m.holdout_rms_px, m.verdict.c_str());
  }
  std::printf("  %s\n  %s\n  %.2f s, %d solves\n", c.choice.c_str(), summary.message.c_str(), summary.seconds, summary.solves);
}

CalibrateOptions Fixed(LensModel lens, RigModel rig) {
  CalibrateOptions o;
  o.lens = lens;
  o.rig = rig;
  o.holdout_folds = 0;
  o.threads = 2;
  return o;
}

void ExpectIntrinsicsNear(const CameraIntrinsics& got, const CameraIntrinsics& truth) {
  EXPECT_LT(std::abs(got.fx / truth.fx - 1), kFocalRelTolerance) << got.fx << " vs " << truth.fx;
  EXPECT_LT(std::abs(got.fy / truth.fy - 1), kFocalRelTolerance) << got.fy << " vs " << truth.fy;
  EXPECT_LT(std::abs(got.cx - truth.cx), kPrincipalPointTolerancePx) << got.cx << " vs " << truth.cx;
  EXPECT_LT(std::abs(got.cy - truth.cy), kPrincipalPointTolerancePx) << got.cy << " vs " << truth.cy;
}

TEST(Calibrate, DefaultRigMeetsTheIssueTolerancesAndPicksTheTrueLensModel) {
  constexpr double kNoisePx = 0.05;
  const Synthetic s = Make(DefaultRig(), kNoisePx, 1);
  CalibrateOptions o;
  o.threads = 2;
  CalibrateSummary summary;
  const Calibration c = Calibrate(s.views, &s.capture, s.rig.board, o, &summary);
  PrintLadder(c, summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  // The true lens has k1 k2 p1 p2 and nothing else: k3 must be tried and refused.
  EXPECT_EQ(c.lens_model, LensModel::kK1K2P) << c.choice;
  ASSERT_GE(c.ladder.size(), 5u);
  EXPECT_FALSE(c.ladder[4].accepted) << c.ladder[4].verdict;
  ExpectIntrinsicsNear(c.camera, s.real.true_camera);
  EXPECT_NEAR(c.residual_sigma_px / kNoisePx, 1, kSigmaRelTolerance);
  const PoseErrors e = ComparePoses(c, s);
  std::printf("  poses: rotation RMS %.4f worst %.4f deg, translation worst %.3f mm over %d\n", e.rotation_rms_deg,
              e.rotation_worst_deg, e.translation_worst_mm, e.used);
  EXPECT_GT(e.used, 50);
  EXPECT_LT(e.rotation_rms_deg, kRotationToleranceDeg);
  EXPECT_LT(e.translation_worst_mm, kTranslationToleranceMm);
  EXPECT_TRUE(c.has_covariance());
  EXPECT_GT(c.projection_sigma_px, 0);
  EXPECT_GT(c.ray_sigma_mm, 0);
  EXPECT_EQ(summary.views_used + summary.views_dropped, static_cast<int>(s.views.size()));
  EXPECT_EQ(SampleCalibrations(c, 4, 1).size(), 4u);  // resampling's draws accept this covariance
}

// Issue 16: the solve count does not grow with the positions, and past the
// 100 views cv::calibrateCamera starts from (the rest by PnP) the result
// still meets the default rig's tolerances.
TEST(Calibrate, FiveTimesThePositionsSameSolvesAndStillWithinTolerance) {
  constexpr double kNoisePx = 0.05;  // the noise the default rig's tolerances are for
  CalibrateOptions o = Fixed(LensModel::kK1K2P, RigModel::kFreePoses);
  o.rig.reset();  // chosen on 5 held-out folds, as by default
  o.holdout_folds = 5;
  constexpr double kNoWorseFactor = 1.2;  // two and a half times that scatter
  int solves[2] = {0, 0};
  double rotation_rms[2] = {0, 0};
  const int counts[2] = {80, 400};  // 80: the default rig's, where its tolerances hold
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(std::to_string(counts[i]) + " positions");
    acquisition::RigSpec rig = DefaultRig();
    rig.positions.count = counts[i];
    const Synthetic s = Make(rig, kNoisePx, 3);
    CalibrateSummary summary;
    const Calibration c = Calibrate(s.views, &s.capture, s.rig.board, o, &summary);
    ASSERT_TRUE(summary.usable) << summary.message;
    solves[i] = summary.solves;
    ExpectIntrinsicsNear(c.camera, s.real.true_camera);
    const PoseErrors e = ComparePoses(c, s);
    std::printf("  %d positions: %s, %d solves, rotation RMS %.4f deg, translation worst %.3f mm\n", counts[i],
                RigModelName(c.rig_model).c_str(), summary.solves, e.rotation_rms_deg, e.translation_worst_mm);
    EXPECT_GT(e.used, counts[i] / 2);
    EXPECT_LT(e.translation_worst_mm, kTranslationToleranceMm);
    rotation_rms[i] = e.rotation_rms_deg;
  }
  EXPECT_GT(solves[0], 1);
  EXPECT_EQ(solves[0], solves[1]);
  // More positions must not make the poses worse (the RMS over 80 poses
  // itself scatters by about 1 / sqrt(2 x 80) = 8 %).
  EXPECT_LT(rotation_rms[1], kNoWorseFactor * rotation_rms[0]);
}

TEST(Calibrate, AtFourTimesTheNoiseErrorsStayWithinThePredictedSigma) {
  constexpr double kNoisePx = 0.2;
  const Synthetic s = Make(DefaultRig(), kNoisePx, 2);
  CalibrateSummary summary;
  const Calibration c =
      Calibrate(s.views, &s.capture, s.rig.board, Fixed(LensModel::kK1K2P, RigModel::kFreePoses), &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_NEAR(c.residual_sigma_px / kNoisePx, 1, kSigmaRelTolerance);
  ExpectWithinPredicted(c, s.real.true_camera);
}

// mrcal's test: re-solve on fresh noise and compare the spread with the
// covariance's prediction.
TEST(Calibrate, CovarianceMatchesMonteCarloResolves) {
  constexpr double kNoisePx = 0.1;
  const acquisition::RigSpec rig = DefaultRig();
  const CalibrateOptions o = Fixed(LensModel::kK1K2P, RigModel::kFreePoses);
  CalibrateOptions fast = o;
  fast.compute_covariance = false;
  fast.use_calibrate_camera = false;  // start at the nominal camera: faster, and the optimum is the same
  const Synthetic ref_data = Make(rig, kNoisePx, 100, 20);
  CalibrateSummary summary;
  const Calibration ref = Calibrate(ref_data.views, &ref_data.capture, rig.board, o, &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_NEAR(ref.residual_sigma_px / kNoisePx, 1, kSigmaRelTolerance);
  // Fixed luminaire points: through the reference's pixel grid at the arm length.
  struct Probe {
    size_t position;
    Eigen::Vector3d point_in_luminaire;
  };
  std::vector<Probe> probes;
  for (size_t i = 0; i < ref.positions.size(); ++i) {
    // Positions posed from their own views (a predicted pose's spread is the
    // gantry scatter, not part of the projection sigma).
    if (!ref.positions[i].used || ref.positions[i].predicted) continue;
    for (int gy = 0; gy < 6; ++gy) {
      for (int gx = 0; gx < 8; ++gx) {
        const Eigen::Vector2d px((gx + 0.5) / 8 * ref.camera.width_px - 0.5, (gy + 0.5) / 6 * ref.camera.height_px - 0.5);
        const Eigen::Vector3d x_cam = rig.gantry.arm_length_m * ref.camera.Unproject(px);
        probes.push_back({i, ref.positions[i].camera_from_luminaire.Inverse() * x_cam});
      }
    }
  }
  const std::vector<std::string> names = {"fx", "fy", "cx", "cy", "k1", "k2", "p1"};
  std::vector<std::vector<double>> values(names.size());
  std::vector<std::vector<Eigen::Vector2d>> pixels(probes.size());
  for (int d = 0; d < kMonteCarloDraws; ++d) {
    const Synthetic s = Make(rig, kNoisePx, 1000 + static_cast<uint64_t>(d), 20);
    const Calibration c = Calibrate(s.views, &s.capture, rig.board, fast);
    const double v[] = {c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy, c.camera.distortion[0], c.camera.distortion[1],
                        c.camera.distortion[2]};
    for (size_t k = 0; k < names.size(); ++k) values[k].push_back(v[k]);
    for (size_t k = 0; k < probes.size(); ++k) {
      ASSERT_TRUE(c.positions[probes[k].position].used);
      pixels[k].push_back(c.camera.Project(c.positions[probes[k].position].camera_from_luminaire * probes[k].point_in_luminaire));
    }
  }
  auto stddev = [](const std::vector<double>& x) {
    double m = 0, s2 = 0;
    for (double v : x) m += v;
    m /= static_cast<double>(x.size());
    for (double v : x) s2 += (v - m) * (v - m);
    return std::sqrt(s2 / static_cast<double>(x.size() - 1));
  };
  for (size_t k = 0; k < names.size(); ++k) {
    const double mc = stddev(values[k]), predicted = Sigma(ref, names[k]);
    std::printf("  %-3s predicted %.4g Monte Carlo %.4g (%.2f)\n", names[k].c_str(), predicted, mc, mc / predicted);
    EXPECT_NEAR(mc / predicted, 1, kMonteCarloParameterTolerance) << names[k];
  }
  double trace = 0;
  for (const auto& p : pixels) {
    std::vector<double> x, y;
    for (const auto& q : p) {
      x.push_back(q.x());
      y.push_back(q.y());
    }
    trace += std::pow(stddev(x), 2) + std::pow(stddev(y), 2);
  }
  const double mc_projection = std::sqrt(trace / static_cast<double>(pixels.size()));
  std::printf("  projection predicted %.4f px Monte Carlo %.4f px\n", ref.projection_sigma_px, mc_projection);
  EXPECT_NEAR(mc_projection / ref.projection_sigma_px, 1, kMonteCarloRelTolerance);
}

class StrongDistortion : public testing::TestWithParam<double> {};

TEST_P(StrongDistortion, ConvergesAndRecoversTheCamera) {
  constexpr double kNoisePx = 0.1;
  acquisition::RigSpec rig = DefaultRig();
  rig.camera.distortion = {};
  rig.camera.distortion[0] = GetParam();
  rig.camera_errors.distortion_sigma.clear();
  const Synthetic s = Make(rig, kNoisePx, 3, 20);
  CalibrateOptions o;
  o.rig = RigModel::kFreePoses;
  o.threads = 2;
  CalibrateSummary summary;
  const Calibration c = Calibrate(s.views, &s.capture, rig.board, o, &summary);
  PrintLadder(c, summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_NE(c.lens_model, LensModel::kNone);
  if (GetParam() < 0) {
    // This lens folds just inside the image corners (see the monotonicity
    // test), beyond every corner a board shows: accepted, and said.
    EXPECT_TRUE(HasDegradation(summary, DegradationCode::kDistortionFoldsBeyondCorners)) << summary.message;
  }
  EXPECT_NEAR(c.camera.distortion[0], GetParam(), kPredictedSigmaMultiple * Sigma(c, "k1"));
  EXPECT_NEAR(c.residual_sigma_px / kNoisePx, 1, kSigmaRelTolerance);
  ExpectWithinPredicted(c, s.real.true_camera);
}

INSTANTIATE_TEST_SUITE_P(K1, StrongDistortion, testing::Values(-0.5, 0.5),
                         [](const testing::TestParamInfo<double>& i) { return i.param < 0 ? "Barrel" : "Pincushion"; });

TEST(Calibrate, GrazingViewsThatDetectionPassedAreDroppedWithTheReason) {
  Synthetic s = Make(DefaultRig(), 0.1, 4, 40);
  int grazing = 0;
  for (ViewObservations& v : s.views) {
    if (!v.usable && v.ids.size() >= 12) {
      v.usable = true;  // a detector that let edge-on boards through
      v.reason.clear();
    }
  }
  CalibrateSummary summary;
  const Calibration c = Calibrate(s.views, &s.capture, s.rig.board, Fixed(LensModel::kK1K2P, RigModel::kFreePoses), &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  for (size_t i = 0; i < s.views.size(); ++i) {
    const ViewOutcome& o = summary.views[i];
    if (!s.views[i].usable) continue;
    if (o.tilt_deg > 80) {
      ++grazing;
      EXPECT_FALSE(o.used);
      EXPECT_EQ(o.drop, DropCode::kGrazing) << o.reason;
      if (o.kind == ViewKind::kPosition) {
        // Its pose is predicted by the gantry fitted to the others.
        const PositionCalibration& p = c.positions[static_cast<size_t>(o.position)];
        EXPECT_TRUE(p.used && p.predicted);
        EXPECT_NE(p.reason.find(o.reason), std::string::npos) << p.reason;  // it quotes the view's reason
      }
    } else {
      EXPECT_TRUE(o.used) << o.image << " " << o.reason;
      EXPECT_EQ(o.drop, DropCode::kNone);
    }
  }
  EXPECT_GT(grazing, 0);
  ExpectWithinPredicted(c, s.real.true_camera);
}

// Under free poses, positions whose board was lost are posed by a gantry
// fitted to the others: each predicted pose is off the truth by no more than
// its covariance (the free poses' scatter about that gantry) allows, and
// without prediction those positions are left out.
TEST(Calibrate, UnseenPositionsGetGantryPosesWithinTheirCovariance) {
  const Synthetic s = Make(DefaultRig(), 0.1, 5, 40);
  CalibrateSummary summary;
  const Calibration c = Calibrate(s.views, &s.capture, s.rig.board, Fixed(LensModel::kK1K2P, RigModel::kFreePoses), &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_NE(c.choice.find("posed by the gantry"), std::string::npos) << c.choice;
  int predicted = 0;
  double worst_sigmas = 0;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    const PositionCalibration& p = c.positions[i];
    ASSERT_TRUE(p.used) << p.reason;
    if (!p.predicted) continue;
    ++predicted;
    const Pose& truth = s.real.true_camera_from_luminaire[i];
    Eigen::Matrix<double, 6, 1> d;
    d << p.camera_from_luminaire.rvec() - truth.rvec(), p.camera_from_luminaire.translation - truth.translation;
    const Eigen::Matrix<double, 6, 6>& cov = c.pose_covariance[i];
    EXPECT_TRUE(c.pose_global_covariance[i].isZero());
    for (int k = 0; k < 6; ++k) {
      ASSERT_GT(cov(k, k), 0) << p.index;
      EXPECT_LT(std::abs(d[k]), kPredictedSigmaMultiple * std::sqrt(cov(k, k))) << "position " << p.index << " component " << k;
      worst_sigmas = std::max(worst_sigmas, std::abs(d[k]) / std::sqrt(cov(k, k)));
    }
  }
  std::printf("  %d predicted poses, worst component %.2f sigma\n", predicted, worst_sigmas);
  EXPECT_GT(predicted, 0);
  // The draws carry that covariance into the calibrations resampling uses.
  EXPECT_NO_THROW(SampleCalibrations(c, 2, 1));

  CalibrateOptions without = Fixed(LensModel::kK1K2P, RigModel::kFreePoses);
  without.predict_unseen_poses = false;
  const Calibration w = Calibrate(s.views, &s.capture, s.rig.board, without);
  int left_out = 0;
  for (const PositionCalibration& p : w.positions) left_out += !p.used && !p.predicted;
  EXPECT_EQ(left_out, predicted);

  // A gantry the free poses scatter about by more than the limit poses nothing.
  CalibrateOptions strict = Fixed(LensModel::kK1K2P, RigModel::kFreePoses);
  strict.max_predicted_scatter_deg = 0.001;
  const Calibration t = Calibrate(s.views, &s.capture, s.rig.board, strict);
  left_out = 0;
  for (const PositionCalibration& p : t.positions) {
    if (p.used) continue;
    ++left_out;
    EXPECT_FALSE(p.predicted) << p.reason;
    EXPECT_FALSE(p.reason.empty());
  }
  EXPECT_EQ(left_out, predicted);
  EXPECT_NE(t.choice.find("cannot pose them"), std::string::npos) << t.choice;
}

TEST(Calibrate, ASingleViewHoldsThePrincipalPointAndSaysSo) {
  const acquisition::RigSpec rig = DefaultRig();
  const Synthetic s = Make(rig, 0.1, 5);
  // The most tilted intrinsics view: one view fixes the focal length only through its tilt.
  size_t best = 0;
  double best_tilt = -1;
  const std::vector<Pose> poses = acquisition::IntrinsicsViewPoses(rig);
  for (size_t i = 0; i < poses.size(); ++i) {
    const double tilt = std::acos(std::abs(poses[i].rotation(2, 2)));
    if (tilt > best_tilt) {
      best_tilt = tilt;
      best = i;
    }
  }
  CalibrateSummary summary;
  CalibrateOptions o;
  o.threads = 2;
  const Calibration c = Calibrate({s.views[best]}, nullptr, rig.board, o, &summary);
  std::printf("  %s\n", summary.message.c_str());
  ASSERT_FALSE(summary.degradations.empty());
  EXPECT_TRUE(HasDegradation(summary, DegradationCode::kSingleView)) << summary.message;
  EXPECT_EQ(c.camera.cx, (rig.camera.width_px - 1) / 2.0);
  EXPECT_EQ(c.camera.cy, (rig.camera.height_px - 1) / 2.0);
  if (summary.usable) {
    ASSERT_TRUE(c.has_covariance());
    EXPECT_EQ(Sigma(c, "cx"), 0);  // held, so no variance
    EXPECT_LT(std::abs(c.camera.fx - s.real.true_camera.fx), kPredictedSigmaMultiple * Sigma(c, "fx") +
                                                                 std::abs(c.camera.cx - s.real.true_camera.cx));
  }
}

TEST(Calibrate, FrontoParallelViewsAreAClearErrorOrUnusable) {
  const acquisition::RigSpec rig = DefaultRig();
  const acquisition::RigRealisation real = acquisition::RealiseRig(rig);
  acquisition::PortableNormal rng(6);
  std::vector<ViewObservations> views;
  for (int i = 0; i < 10; ++i) {
    Pose camera_from_board;
    const Eigen::Vector2d centre = rig.board.pattern_center_m();
    camera_from_board.translation = Eigen::Vector3d(-centre.x() + 0.05 * (i % 3 - 1), -centre.y() + 0.04 * (i % 2), 0.9 + 0.05 * i);
    ViewObservations v = Observe(real.true_camera, rig.board, camera_from_board, 0.1, rng);
    v.image = "fronto_" + std::to_string(i) + ".png";
    views.push_back(v);
  }
  CalibrateOptions o;
  o.threads = 2;
  o.lens = LensModel::kNone;
  CalibrateSummary summary;
  try {
    Calibrate(views, nullptr, rig.board, o, &summary);
    std::printf("  %s\n", summary.message.c_str());
    EXPECT_FALSE(summary.usable);
    EXPECT_TRUE(HasDegradation(summary, DegradationCode::kFocalUnobservable) ||
                HasDegradation(summary, DegradationCode::kPrincipalPointUnobservable) ||
                HasDegradation(summary, DegradationCode::kCovarianceRankDeficient))
        << summary.message;
  } catch (const Error& e) {
    std::printf("  error: %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("views"), std::string::npos);
  }
}

TEST(Calibrate, NaNCornersAreAnErrorNamingTheViewAndCorner) {
  const Synthetic s0 = Make(DefaultRig(), 0.1, 7, 3);
  std::vector<ViewObservations> views = s0.views;
  views[2].pixels[3].x() = std::nan("");
  try {
    Calibrate(views, &s0.capture, s0.rig.board, CalibrateOptions{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(views[2].image), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pixels[3]"), std::string::npos) << e.what();
  }
}

TEST(Calibrate, OptionsAreValidatedByName) {
  CalibrateOptions o;
  o.holdout_folds = 1;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "holdout_folds");
  }
  o = {};
  o.robust_loss_scale_px = 0;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.max_predicted_scatter_deg = -1;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "max_predicted_scatter_deg");
  }
  EXPECT_THROW(Calibrate({}, nullptr, DefaultRig().board, CalibrateOptions{}), Error);
}

TEST(Calibrate, MonotonicityCatchesALensThatFoldsInsideTheImage) {
  CameraIntrinsics c = DefaultRig().camera;
  EXPECT_TRUE(DistortionMonotonic(c));
  c.distortion = {};
  c.distortion[0] = -1.2;  // r (1 - 1.2 r^2) peaks at r = 0.53, inside the corner radius 0.57
  EXPECT_FALSE(DistortionMonotonic(c));
  EXPECT_LT(MonotonicFraction(c), 0.7);
  c.distortion[0] = -0.5;  // r (1 - 0.5 r^2) peaks at 0.544, just short of the corner radius 0.571
  EXPECT_FALSE(DistortionMonotonic(c));
  EXPECT_GT(MonotonicFraction(c), 0.9);
  c.distortion[0] = -0.4;
  EXPECT_TRUE(DistortionMonotonic(c));
}

// Without jitter the parametric gantry explains every position; with a large
// jitter it cannot, and free poses win.
class RigChoice : public testing::TestWithParam<double> {};

TEST_P(RigChoice, ParametricGantryOnlyWhenTheRigFollowsIt) {
  acquisition::RigSpec rig = DefaultRig();
  rig.errors.jitter_deg.sigma = GetParam();
  const Synthetic s = Make(rig, 0.1, 8, 30);
  CalibrateOptions o;
  o.lens = LensModel::kK1K2P;
  o.threads = 2;
  CalibrateSummary summary;
  const Calibration c = Calibrate(s.views, &s.capture, rig.board, o, &summary);
  PrintLadder(c, summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  if (GetParam() == 0) {
    ASSERT_EQ(c.rig_model, RigModel::kParametricGantry) << c.choice;
    // Every position gets a pose, the grazing ones predicted.
    for (const PositionCalibration& p : c.positions) EXPECT_TRUE(p.used);
    // And they are no worse than free poses on the same data (the common
    // error from the principal point's sigma dominates both).
    CalibrateOptions free = o;
    free.rig = RigModel::kFreePoses;
    const Calibration f = Calibrate(s.views, &s.capture, rig.board, free);
    const PoseErrors e = ComparePoses(c, s), ef = ComparePoses(f, s);
    std::printf("  rotation RMS parametric %.4f free %.4f deg\n", e.rotation_rms_deg, ef.rotation_rms_deg);
    EXPECT_LE(e.rotation_rms_deg, ef.rotation_rms_deg);
  } else {
    EXPECT_EQ(c.rig_model, RigModel::kFreePoses) << c.choice;
  }
}

INSTANTIATE_TEST_SUITE_P(Jitter, RigChoice, testing::Values(0.0, 0.05),
                         [](const testing::TestParamInfo<double>& i) { return i.param == 0 ? "None" : "Large"; });

}  // namespace
}  // namespace nfp::calibration
