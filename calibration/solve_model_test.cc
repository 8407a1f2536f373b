// The solver's templated models against the acquisition library's own
// (the simulator's truth): projection, parametric gantry, and Ceres's
// automatic derivatives against numeric ones.
#include "solve_model.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <numbers>

#include "nfp/acquisition/gantry.h"

namespace nfp::calibration::internal {
namespace {

// The templated projection evaluates the same expressions as
// CameraIntrinsics::Project; only rounding may differ (a few ulp of ~500 px).
constexpr double kProjectionAgreementPx = 1e-10;
// Poses: the same rotations by two routes (Rodrigues matrix vs ceres's
// AngleAxisRotatePoint), rounding only, on points ~1 m away.
constexpr double kPoseAgreementM = 1e-12;
// GradientChecker: automatic against central numeric differences, relative.
constexpr double kGradientRelativePrecision = 1e-6;

acquisition::CameraIntrinsics StrongLens() {
  acquisition::CameraIntrinsics c;
  c.width_px = 640;
  c.height_px = 480;
  c.fx = 702.5;
  c.fy = 698.25;
  c.cx = 321.2;
  c.cy = 238.7;
  c.distortion = {-0.31, 0.12, 0.0012, -0.0007, -0.02, 0.05, -0.01, 0.003, 0.0009, -0.0004, 0.0006, 0.0002};
  return c;
}

TEST(SolveModel, ProjectionEqualsCameraIntrinsicsProject) {
  const acquisition::CameraIntrinsics c = StrongLens();
  const double intrinsics[4] = {c.fx, c.fy, c.cx, c.cy};
  double worst = 0;
  for (double x = -0.5; x <= 0.5; x += 0.05) {
    for (double y = -0.4; y <= 0.4; y += 0.05) {
      const Eigen::Vector3d p(x * 1.3, y * 1.3, 1.3);
      double pixel[2];
      ProjectOpenCv(intrinsics, c.distortion.data(), p.data(), pixel);
      const Eigen::Vector2d expected = c.Project(p);
      worst = std::max({worst, std::abs(pixel[0] - expected.x()), std::abs(pixel[1] - expected.y())});
    }
  }
  EXPECT_LT(worst, kProjectionAgreementPx);
}

TEST(SolveModel, ParametricGantryEqualsTrueCameraFromLuminaire) {
  acquisition::GantryGeometry geometry;
  geometry.arm_length_m = 1.1;
  geometry.center_in_luminaire_m = {0.01, -0.02, 0.03};
  acquisition::GantryErrors e;
  e.azimuth_offset_deg = 0.3;
  e.elevation_offset_deg = -0.2;
  e.arm_length_error_m = 0.004;
  e.mount_offset_m = {0.003, -0.002, 0.005};
  e.mount_tilt_deg = {0.4, -0.3, 0.2};
  e.jitter_deg = {Eigen::Vector2d::Zero()};
  const double g[kGantrySize] = {e.azimuth_offset_deg, e.elevation_offset_deg, e.arm_length_error_m,
                                 e.mount_offset_m.x(),  e.mount_offset_m.y(),  e.mount_offset_m.z(),
                                 e.mount_tilt_deg.x(),  e.mount_tilt_deg.y(),  e.mount_tilt_deg.z()};
  for (const acquisition::GantryAngles a : {acquisition::GantryAngles{-90, 0}, acquisition::GantryAngles{-45, 30},
                                            acquisition::GantryAngles{-5, 200}, acquisition::GantryAngles{60, -100}}) {
    const acquisition::Pose truth = acquisition::TrueCameraFromLuminaire(geometry, a, e, 0);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.2, -0.1, 0.05)}) {
      Eigen::Vector3d got;
      GantryCameraFromLuminaire(geometry, a, g, p.data(), got.data());
      EXPECT_LT((got - truth * p).norm(), kPoseAgreementM) << a.latitude_deg << " " << a.longitude_deg;
    }
  }
}

TEST(SolveModel, AutomaticDerivativesAgreeWithNumericOnes) {
  // No Jacobian here is hand-written; this checks the templated code is
  // differentiable as written (no branch or cast that drops the derivative).
  const acquisition::CameraIntrinsics c = StrongLens();
  std::vector<double> intrinsics = {c.fx, c.fy, c.cx, c.cy};
  std::vector<double> distortion(c.distortion.begin(), c.distortion.end());
  std::vector<double> pose = {0.1, -0.2, 0.05, 0.02, -0.03, 0.9};
  std::vector<double> gantry = {0.1, -0.05, 0.002, 0.001, -0.002, 0.003, 0.2, -0.1, 0.3};
  ceres::NumericDiffOptions numeric;
  // No ProbeResults here: its Eigen matrices are allocated inside libceres and
  // freed in this binary, which AddressSanitizer reports as a bad free
  // (Eigen's aligned allocation differs across the library boundary).
  {
    std::unique_ptr<ceres::CostFunction> f(PoseReprojection::Create({300, 200}, {0.12, -0.08, 0.0}));
    ceres::GradientChecker checker(f.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), numeric);
    const double* params[3] = {intrinsics.data(), distortion.data(), pose.data()};
    EXPECT_TRUE(checker.Probe(params, kGradientRelativePrecision, nullptr));
  }
  {
    acquisition::GantryGeometry geometry;
    std::unique_ptr<ceres::CostFunction> f(
        GantryReprojection::Create({300, 200}, {0.12, -0.08, 0.0}, geometry, acquisition::GantryAngles{-40, 75}));
    ceres::GradientChecker checker(f.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), numeric);
    const double* params[3] = {intrinsics.data(), distortion.data(), gantry.data()};
    EXPECT_TRUE(checker.Probe(params, kGradientRelativePrecision, nullptr));
  }
}

}  // namespace
}  // namespace nfp::calibration::internal
