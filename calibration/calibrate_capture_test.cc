// End to end: simulate a small capture (rendered frames), detect the board
// in every frame, calibrate, and compare with truth/camera_poses.yaml, which
// only this test reads.
#include <gtest/gtest.h>

#include "nfp/test_support/rig_text.h"
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/acquisition/rig.h"
#include "nfp/acquisition/scene.h"
#include "nfp/calibration/calibrate.h"
#include "nfp/core/file_io.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;

// Rendered 320 x 240 frames, 8 intrinsics views and the few positions whose
// board is under 75 deg: a looser bar than the synthetic tests'. Measured:
// fx 0.19 % off, principal point 0.75 px off, rotation RMS 0.14 deg.
constexpr double kFocalRelTolerance = 4e-3;
constexpr double kPrincipalPointTolerancePx = 1.5;
// A principal point error is a camera rotation: 1.5 px at fx = 350 px is 0.25 deg.
constexpr double kRotationRmsToleranceDeg = 0.25;
constexpr double kResidualRmsMaxPx = 0.3;  // good detections on rendered boards

using test_support::Replace;

TEST(CalibrateCapture, SimulatedCaptureThroughDetectionMatchesTheTruth) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_calibrate_capture_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The default rig at 320 x 240, 12 positions, 8 intrinsics views, one exposure.
  std::string text = ReadFile(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml", 1 << 20);
  text = Replace(text, "count: 80", "count: 12");
  text = Replace(text, "views: 12", "views: 8");
  text = test_support::ShrinkDefaultCamera(text, 2);
  text = Replace(text, "luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.004]");
  const fs::path rig_file = dir / "rig.yaml";
  WriteFileAtomic(rig_file, text);
  const fs::path scene_file = fs::path(NFP_SCENES_DIR) / "lamp.yaml";
  acquisition::SimulateOptions sim;
  sim.truth_grid = GridShape{{2, 2, 2, 2}};
  sim.truth_first_samples = 2;
  sim.truth_target_noise = 0;
  sim.luminance_subsamples_per_axis = 1;
  sim.threads = 2;
  const fs::path capture_dir = dir / "capture";
  acquisition::SimulateCapture(acquisition::LoadRigSpec(rig_file), acquisition::LoadScene(scene_file), rig_file,
                               scene_file, capture_dir, sim);

  const acquisition::CaptureManifest capture = acquisition::ReadCaptureManifest(capture_dir);
  DetectOptions detect;
  detect.threads = 2;
  CalibrateOptions options;
  options.threads = 2;
  CalibrateSummary summary;
  const Calibration c = CalibrateCapture(capture, detect, options, &summary);
  for (const ModelScore& m : c.ladder) std::printf("  %s %s: %s\n", LensModelName(m.lens).c_str(), RigModelName(m.rig).c_str(), m.verdict.c_str());
  std::printf("  %s\n", summary.message.c_str());
  ASSERT_TRUE(summary.usable) << summary.message;
  // The automatic ladder is compared with OpenCV's default lens model for the report.
  const OpenCvDefaultComparison& opencv = summary.opencv_default;
  std::printf("  vs OpenCV: %s\n", opencv.differs ? opencv.text.c_str() : "the same model");
  EXPECT_EQ(opencv.differs, c.lens_model != LensModel::kK1K2PK3);
  if (opencv.differs) {
    EXPECT_NE(opencv.text.find(LensModelName(c.lens_model)), std::string::npos) << opencv.text;
    EXPECT_EQ(opencv.fx_change_px, opencv.opencv_default.fx - c.camera.fx);
    EXPECT_EQ(opencv.cy_change_px, opencv.opencv_default.cy - c.camera.cy);
  }

  const acquisition::CameraPosesRecord truth = acquisition::ReadCameraPosesYaml(capture_dir / "truth" / "camera_poses.yaml");
  const acquisition::CameraIntrinsics& t = truth.true_camera;
  std::printf("  fx %.3f (true %.3f) cx %.3f (%.3f) cy %.3f (%.3f), residual RMS %.4f px\n", c.camera.fx, t.fx, c.camera.cx,
              t.cx, c.camera.cy, t.cy, c.residual_rms_px);
  EXPECT_LT(std::abs(c.camera.fx / t.fx - 1), kFocalRelTolerance);
  EXPECT_LT(std::abs(c.camera.fy / t.fy - 1), kFocalRelTolerance);
  EXPECT_LT(std::abs(c.camera.cx - t.cx), kPrincipalPointTolerancePx);
  EXPECT_LT(std::abs(c.camera.cy - t.cy), kPrincipalPointTolerancePx);
  EXPECT_LT(c.residual_rms_px, kResidualRmsMaxPx);
  ASSERT_EQ(c.positions.size(), truth.true_camera_from_luminaire.size());
  double r2 = 0;
  int used = 0;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    if (!c.positions[i].used) continue;
    const Eigen::Matrix3d d = c.positions[i].camera_from_luminaire.rotation * truth.true_camera_from_luminaire[i].rotation.transpose();
    r2 += std::pow(Eigen::AngleAxisd(d).angle() * 180 / std::numbers::pi, 2);
    ++used;
  }
  ASSERT_GT(used, 0);
  std::printf("  rotation RMS %.4f deg over %d positions\n", std::sqrt(r2 / used), used);
  EXPECT_LT(std::sqrt(r2 / used), kRotationRmsToleranceDeg);
  // Resampling draws calibrations from the covariance: the held entries
  // (zero variance) must not stop it.
  EXPECT_EQ(SampleCalibrations(c, 4, 1).size(), 4u);
  // The file round-trips through the coordinator's writer and reader.
  WriteCalibrationYaml(dir / "calibration.yaml", c);
  const Calibration back = ReadCalibrationYaml(dir / "calibration.yaml");
  EXPECT_EQ(back.lens_model, c.lens_model);
  EXPECT_NEAR(back.camera.fx, c.camera.fx, 1e-9 * c.camera.fx);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nfp::calibration
