#include "nfp/calibration/calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <random>

#include "nfp/acquisition/gantry.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "calibration_yaml_fuzz.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;
using acquisition::Pose;

// A free-pose calibration whose covariance is the exact inverse of a random
// block-arrow Hessian (global parameters coupled to every pose, poses coupled
// to nothing else), as a bundle adjustment produces. Returns the full
// covariance through `full` (global first, then 6 per position).
Calibration ArrowCalibration(int positions, Eigen::MatrixXd* full) {
  Calibration c;
  c.lens_model = LensModel::kK1K2;
  c.rig_model = RigModel::kFreePoses;
  c.camera.width_px = 640;
  c.camera.height_px = 480;
  c.camera.fx = c.camera.fy = 700;
  c.camera.cx = 319.5;
  c.camera.cy = 239.5;
  c.camera.distortion[0] = -0.12;
  c.camera.distortion[1] = 0.05;
  c.global_names = GlobalParameterNames(c.lens_model, c.rig_model);
  const int n = static_cast<int>(c.global_names.size());
  const int total = n + 6 * positions;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(total, total);
  auto random_spd = [&](int size) {
    Eigen::MatrixXd a(size, size);
    for (int i = 0; i < size * size; ++i) a.data()[i] = normal(rng);
    return Eigen::MatrixXd(a * a.transpose() + size * Eigen::MatrixXd::Identity(size, size));
  };
  // The global block is what the poses' coupling needs plus a little: the
  // Schur complement is then small, the global parameters uncertain, and
  // poses strongly correlated through them (as with a weakly seen lens).
  Eigen::MatrixXd global = 0.1 * random_spd(n) / n;
  for (int j = 0; j < positions; ++j) {
    const int o = n + 6 * j;
    h.block(o, o, 6, 6) = random_spd(6);
    for (int r = 0; r < 6; ++r) {
      for (int q = 0; q < n; ++q) h(o + r, q) = h(q, o + r) = 1.5 * normal(rng);
    }
    global += h.block(0, o, n, 6) * h.block(o, o, 6, 6).inverse() * h.block(o, 0, 6, n);
  }
  h.topLeftCorner(n, n) = global;
  *full = h.inverse() * 1e-4;
  c.global_covariance = full->topLeftCorner(n, n);
  for (int j = 0; j < positions; ++j) {
    PositionCalibration p;
    p.index = j;
    p.used = true;
    p.nominal_angles = {-30.0 - j, 45.0 * j};
    p.camera_from_luminaire = Pose::FromRvecTvec({0.1 * j, 0.2, -0.3}, {0.01 * j, -0.02, 1.0});
    p.corners = 60;
    p.rms_px = 0.1;
    c.positions.push_back(p);
    const int o = n + 6 * j;
    c.pose_covariance.emplace_back(full->block(o, o, 6, 6));
    c.pose_global_covariance.emplace_back(full->block(o, 0, 6, n));
  }
  return c;
}

// The parameter vector of `c` relative to `base`: global values, then each
// pose's (rvec, tvec) minus the base's.
Eigen::VectorXd Flatten(const Calibration& c, const Calibration& base) {
  const Eigen::VectorXd g = c.GlobalParameters() - base.GlobalParameters();
  Eigen::VectorXd out(g.size() + 6 * static_cast<Eigen::Index>(c.positions.size()));
  out.head(g.size()) = g;
  for (size_t j = 0; j < c.positions.size(); ++j) {
    const Eigen::Index o = g.size() + 6 * static_cast<Eigen::Index>(j);
    out.segment<3>(o) = c.positions[j].camera_from_luminaire.rvec() - base.positions[j].camera_from_luminaire.rvec();
    out.segment<3>(o + 3) = c.positions[j].camera_from_luminaire.translation - base.positions[j].camera_from_luminaire.translation;
  }
  return out;
}

TEST(SampleCalibrations, DrawsHaveTheFullCovarianceIncludingPosePoseTerms) {
  // Pose-pose covariances are not stored: they follow from the conditional
  // draw. 20000 draws estimate a covariance entry to about
  // sqrt(2 / 20000) = 1 % of the diagonal scale; 5 % leaves room for the
  // largest of a few hundred entries.
  constexpr int kDraws = 20000;
  constexpr double kTolerance = 0.05;  // of sqrt(C_ii C_jj)
  Eigen::MatrixXd full;
  const Calibration c = ArrowCalibration(3, &full);
  const std::vector<Calibration> draws = SampleCalibrations(c, kDraws, 11);
  ASSERT_EQ(draws.size(), static_cast<size_t>(kDraws));
  Eigen::MatrixXd samples(full.rows(), kDraws);
  for (int d = 0; d < kDraws; ++d) samples.col(d) = Flatten(draws[static_cast<size_t>(d)], c);
  const Eigen::VectorXd mean = samples.rowwise().mean();
  const Eigen::MatrixXd centred = samples.colwise() - mean;
  const Eigen::MatrixXd empirical = centred * centred.transpose() / (kDraws - 1);
  double worst = 0;
  for (Eigen::Index i = 0; i < full.rows(); ++i) {
    for (Eigen::Index j = 0; j < full.cols(); ++j) {
      worst = std::max(worst, std::abs(empirical(i, j) - full(i, j)) / std::sqrt(full(i, i) * full(j, j)));
    }
  }
  EXPECT_LT(worst, kTolerance);
  // And poses really are correlated with each other, so the check above tested something.
  constexpr double kStrongCorrelation = 0.3;
  const Eigen::Index n = static_cast<Eigen::Index>(c.global_names.size());
  double strongest = 0;
  for (Eigen::Index i = n; i < n + 6; ++i) {
    for (Eigen::Index j = n + 6; j < n + 12; ++j) {
      strongest = std::max(strongest, std::abs(full(i, j)) / std::sqrt(full(i, i) * full(j, j)));
    }
  }
  EXPECT_GT(strongest, kStrongCorrelation);
}

TEST(SampleCalibrations, RefusesWithoutOrWithABrokenCovariance) {
  EXPECT_THROW(SampleCalibrations(KnownCalibration({}, {}), 3, 1), Error);
  Eigen::MatrixXd full;
  Calibration c = ArrowCalibration(2, &full);
  EXPECT_THROW(SampleCalibrations(c, 0, 1), Error);
  c.global_covariance(0, 0) = -1;
  EXPECT_THROW(SampleCalibrations(c, 3, 1), Error);
}

TEST(WithParameters, ParametricGantryPosesAreTheGantryModel) {
  Calibration c;
  c.rig_model = RigModel::kParametricGantry;
  c.lens_model = LensModel::kNone;
  c.camera.fx = c.camera.fy = 700;
  c.nominal_gantry.arm_length_m = 1.2;
  c.global_names = GlobalParameterNames(c.lens_model, c.rig_model);
  const std::vector<acquisition::GantryAngles> angles = {{-80, 0}, {-40, 100}, {-10, 250}};
  for (size_t i = 0; i < angles.size(); ++i) {
    c.positions.push_back({.index = static_cast<int>(i), .nominal_angles = angles[i], .used = true});
  }
  Eigen::VectorXd g = c.GlobalParameters();
  // fx fy cx cy, then the nine gantry parameters
  g.tail(9) << 0.05, -0.03, 0.002, 0.001, -0.002, 0.003, 0.2, -0.1, 0.3;
  const Calibration moved = WithParameters(c, g);
  acquisition::GantryErrors errors;
  errors.azimuth_offset_deg = 0.05;
  errors.elevation_offset_deg = -0.03;
  errors.arm_length_error_m = 0.002;
  errors.mount_offset_m = {0.001, -0.002, 0.003};
  errors.mount_tilt_deg = {0.2, -0.1, 0.3};
  errors.jitter_deg.assign(angles.size(), Eigen::Vector2d::Zero());
  for (size_t i = 0; i < angles.size(); ++i) {
    const Pose expected = acquisition::TrueCameraFromLuminaire(c.nominal_gantry, angles[i], errors, static_cast<int>(i));
    EXPECT_LT((moved.positions[i].camera_from_luminaire.translation - expected.translation).norm(), 1e-15);
    EXPECT_LT((moved.positions[i].camera_from_luminaire.rotation - expected.rotation).norm(), 1e-15);
  }
  EXPECT_THROW(WithParameters(c, Eigen::VectorXd::Zero(3)), Error);
}

TEST(CalibrationYaml, RoundTripsExactly) {
  const fs::path path = fs::temp_directory_path() / ("nfp_calibration_" + std::to_string(::getpid()) + ".yaml");
  Eigen::MatrixXd full;
  Calibration c = ArrowCalibration(3, &full);
  c.positions[1].used = false;
  c.positions[1].reason = "edge-on (\"84 deg\")";
  c.positions[1].rms_px = std::numeric_limits<double>::quiet_NaN();
  c.pose_covariance[1].setZero();
  c.pose_global_covariance[1].setZero();
  c.positions[2].predicted = true;  // posed by the gantry: its covariance has no cross block
  c.pose_global_covariance[2].setZero();
  c.observations = 1234;
  c.degrees_of_freedom = 2000;
  c.residual_rms_px = 0.11;
  c.residual_sigma_px = 0.112;
  c.projection_sigma_px = 0.03;
  c.ray_sigma_mm = 0.04;
  c.choice = "k1k2: the next rung's p1 was not significant";
  c.ladder.push_back({.lens = LensModel::kK1, .parameters = 5, .train_rms_px = 0.3, .holdout_rms_px = 0.31,
                      .accepted = true, .verdict = "better"});
  WriteCalibrationYaml(path, c);
  const Calibration r = ReadCalibrationYaml(path);
  // Poses are stored as rotation matrices: rvec comes back to an ulp or two.
  constexpr double kRvecRoundTrip = 1e-15;
  for (size_t j = 0; j < c.positions.size(); ++j) {
    if (!c.positions[j].used) continue;
    EXPECT_LT((r.positions[j].camera_from_luminaire.rvec() - c.positions[j].camera_from_luminaire.rvec()).norm(),
              kRvecRoundTrip);
    EXPECT_EQ(r.positions[j].camera_from_luminaire.translation, c.positions[j].camera_from_luminaire.translation);
  }
  // Everything else is exact.
  auto without_rvec = [](const std::string& text) {
    std::string out;
    size_t start = 0;
    while (start < text.size()) {
      const size_t end = std::min(text.find('\n', start), text.size());
      const std::string line = text.substr(start, end - start);
      if (line.find("rvec:") == std::string::npos) out += line + "\n";
      start = end + 1;
    }
    return out;
  };
  EXPECT_EQ(without_rvec(FormatCalibrationYaml(r)), without_rvec(FormatCalibrationYaml(c)));
  EXPECT_EQ(r.camera.distortion, c.camera.distortion);
  EXPECT_EQ(r.global_covariance, c.global_covariance);
  EXPECT_EQ(r.pose_global_covariance[2], c.pose_global_covariance[2]);
  EXPECT_EQ(r.pose_covariance[2], c.pose_covariance[2]);
  EXPECT_TRUE(r.positions[2].predicted);
  EXPECT_FALSE(r.positions[0].predicted);
  EXPECT_FALSE(r.positions[1].used);
  EXPECT_EQ(r.positions[1].reason, c.positions[1].reason);
  EXPECT_TRUE(std::isnan(r.positions[1].rms_px));
  ASSERT_EQ(r.ladder.size(), 1u);
  EXPECT_EQ(r.ladder[0].verdict, "better");

  // A damaged file names its line and field.
  std::string text = ReadFile(path, 1 << 24);
  const size_t at = text.find("lens_model: k1k2");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 16, "lens_model: k9");
  WriteFileAtomic(path, text);
  try {
    ReadCalibrationYaml(path);
    ADD_FAILURE() << "accepted lens_model k9";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "lens_model") << e.what();
    EXPECT_GT(e.info().line, 0) << e.what();
  }
  fs::remove(path);
}

// Found by fuzzing: global_parameters.values overrode camera_matrix after
// its checks (fx = 0 was read, then written as a file the reader refuses),
// and a parameter listed twice took the later value silently.
TEST(CalibrationYaml, GlobalValuesMustAgreeAndNamesBeDistinct) {
  const fs::path path = fs::temp_directory_path() / ("nfp_calibration_values_" + std::to_string(::getpid()) + ".yaml");
  Eigen::MatrixXd full;
  Calibration c = ArrowCalibration(2, &full);
  c.camera.fx = 700.25;
  const std::string text = FormatCalibrationYaml(c);
  auto error = [&](const std::string& from, const std::string& to) {
    std::string edited = text;
    const size_t at = edited.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) edited.replace(at, from.size(), to);
    WriteFileAtomic(path, edited);
    try {
      ReadCalibrationYaml(path);
    } catch (const Error& e) {
      return e.info();
    }
    ADD_FAILURE() << "accepted " << to;
    return ErrorInfo{};
  };
  ErrorInfo e = error("global_parameters:\n  names: [fx, fy, cx, cy, k1, k2]\n  values: {rows: 1, cols: 6, dt: d, data: [700.25,",
            "global_parameters:\n  names: [fx, fy, cx, cy, k1, k2]\n  values: {rows: 1, cols: 6, dt: d, data: [0,");
  EXPECT_EQ(e.field, "global_parameters.values");
  EXPECT_GT(e.line, 0);
  EXPECT_EQ(e.rule, "value 0 (fx = 0) disagrees with the file's fx = 700.25");
  e = error("names: [fx, fy, cx, cy, k1, k2]", "names: [fx, fy, cx, cy, k1, fx]");
  EXPECT_EQ(e.field, "global_parameters.names");
  EXPECT_EQ(e.rule, "parameter 'fx' is listed twice");
  fs::remove(path);
}

// A lens that folds over inside the image (k1 = -3 at this field of view)
// is refused when read, naming the field, as the manifest's camera is: else
// resampling fails later at the first pixel it cannot unproject.
TEST(CalibrationYaml, LensMustBeInvertibleOverTheImage) {
  const fs::path path = fs::temp_directory_path() / ("nfp_calibration_fold_" + std::to_string(::getpid()) + ".yaml");
  Eigen::MatrixXd full;
  Calibration c = ArrowCalibration(2, &full);
  EXPECT_NO_THROW(c.camera.CheckInvertibleOverImage());
  c.camera.distortion[0] = -3;
  EXPECT_THROW(c.camera.CheckInvertibleOverImage(), Error);
  WriteCalibrationYaml(path, c);
  try {
    ReadCalibrationYaml(path);
    ADD_FAILURE() << "accepted a lens that folds over";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "distortion_coefficients") << e.what();
    EXPECT_GT(e.info().line, 0) << e.what();
    EXPECT_NE(e.info().rule.find("cannot be inverted over the image: pixel"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(CalibrationYaml, KnownCalibrationsRoundTrip) {
  const fs::path path = fs::temp_directory_path() / ("nfp_known_" + std::to_string(::getpid()) + ".yaml");
  acquisition::CameraIntrinsics camera;
  camera.width_px = 320;
  camera.height_px = 240;
  camera.fx = camera.fy = 350;
  camera.cx = 159.5;
  camera.cy = 119.5;
  const Calibration c = KnownCalibration(camera, {Pose::FromRvecTvec({0, 0, 0.1}, {0, 0, 1})}, {{-90, 0}});
  WriteCalibrationYaml(path, c);
  const Calibration r = ReadCalibrationYaml(path);
  EXPECT_FALSE(r.has_covariance());
  ASSERT_EQ(r.positions.size(), 1u);
  EXPECT_LT((r.positions[0].camera_from_luminaire.rvec() - Eigen::Vector3d(0, 0, 0.1)).norm(), 1e-15);
  const Calibration empty = KnownCalibration(camera, {});
  WriteCalibrationYaml(path, empty);
  EXPECT_TRUE(ReadCalibrationYaml(path).positions.empty());
  fs::remove(path);
}

TEST(Names, RoundTripAndRejectUnknown) {
  for (int i = 0; i < kLensModelCount; ++i) {
    const auto m = static_cast<LensModel>(i);
    EXPECT_EQ(ParseLensModel(LensModelName(m)), m);
  }
  EXPECT_THROW(ParseLensModel("k2"), Error);
  EXPECT_EQ(ParseRigModel(RigModelName(RigModel::kParametricGantry)), RigModel::kParametricGantry);
  EXPECT_THROW(ParseRigModel("free"), Error);
  EXPECT_EQ(GlobalParameterNames(LensModel::kK1K2P, RigModel::kFreePoses).size(), 8u);
  EXPECT_EQ(GlobalParameterNames(LensModel::kThinPrism, RigModel::kParametricGantry).size(), 4u + 12u + 9u);
}

// The fuzzer's seeds must parse (a seed the reader refuses only tests the
// refusal), and every input it once crashed on (fuzz/regressions_calibration_yaml/,
// committed with the fix) must now parse or be an nfp::Error, never another
// exception or a broken promise (the harness's own checks, calibration_yaml_fuzz.h).
TEST(CalibrationYamlFuzz, SeedsParseAndRegressionsParseOrThrow) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_calibration_fuzz_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  constexpr uint64_t kMaxFile = 4 << 20;  // io::kMaxYamlBytes
  int seeds = 0, regressions = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "corpus_calibration_yaml")) {
    SCOPED_TRACE(entry.path().string());
    EXPECT_TRUE(fuzz::FuzzCalibrationYaml(dir / "calibration.yaml", ReadFile(entry.path(), kMaxFile)));
    ++seeds;
  }
  for (const auto& entry : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "regressions_calibration_yaml")) {
    if (entry.path().filename() == ".gitkeep") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(fuzz::FuzzCalibrationYaml(dir / "calibration.yaml", ReadFile(entry.path(), kMaxFile)));
    ++regressions;
  }
  EXPECT_GE(seeds, 2);
  RecordProperty("regressions", regressions);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nfp::calibration
