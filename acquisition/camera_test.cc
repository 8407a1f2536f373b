#include "nfp/acquisition/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// The requirement for Project against cv::projectPoints, worst case.
// Both evaluate the same formula in double, so the real gap is ~1e-12 px.
constexpr double kProjectVsOpenCvTolerance_px = 1e-6;
// Undistort converges to a residual of 1e-12 and then takes one more Newton
// step; 1e-10 (worst case, normalised units) leaves room for a Jacobian with
// singular values down to 0.01 near the edge of a strong k1 = -0.5 field.
constexpr double kUndistortRoundTripTolerance = 1e-10;
// Worst-case angle between p and Unproject(Project(p)): the same budget.
constexpr double kUnprojectAngleTolerance_rad = 1e-9;
// Pixel round trip Project(Unproject(pixel)), worst case: 1e-10 normalised
// times fx ~ 500 px.
constexpr double kPixelRoundTripTolerance_px = 1e-7;
// Rotation matrices from Eigen and cv::Rodrigues, worst element: both are
// closed forms in double, so a few ulps of 1.
constexpr double kRotationTolerance = 1e-12;
// Rigid transforms of points ~1-3 m: a few ulps of the coordinates, worst case.
constexpr double kRigidTransformTolerance_m = 1e-14;
// Unit vectors from normalized(): a few ulps of 1.
constexpr double kUnitNormTolerance = 1e-15;
constexpr int kRandomPoints = 2000;

struct DistortionCase {
  std::string name;
  std::array<double, kDistortionCoefficients> d;  // k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4
};

std::vector<DistortionCase> Cases() {
  return {
      {"None", {}},
      {"K1Minus0p5", {-0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}},
      {"K1Plus0p5", {0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}},
      {"K1K2K3P1P2", {-0.28, 0.09, 1.2e-3, -8e-4, -0.015, 0, 0, 0, 0, 0, 0, 0}},
      {"Rational", {0.2, 0.05, 0, 0, 0.01, 0.3, 0.02, 0.01, 0, 0, 0, 0}},
      {"ThinPrism", {-0.1, 0, 0, 0, 0, 0, 0, 0, 0.01, -0.002, -0.008, 0.001}},
      {"All", {0.1, -0.05, 1e-3, -5e-4, 0.01, 0.05, -0.01, 0.002, 1e-3, -2e-4, 5e-4, 1e-4}},
  };
}

CameraIntrinsics MakeCamera(const std::array<double, kDistortionCoefficients>& d) {
  CameraIntrinsics c;
  c.width_px = 640;
  c.height_px = 480;
  c.fx = 520.5;
  c.fy = 510.25;
  c.cx = 319.7;
  c.cy = 241.3;
  c.distortion = d;
  return c;
}

// A normalised undistorted point whose pinhole projection lies in the image.
Eigen::Vector2d RandomInField(const CameraIntrinsics& c, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-0.5, c.width_px - 0.5), v(-0.5, c.height_px - 0.5);
  return {(u(rng) - c.cx) / c.fx, (v(rng) - c.cy) / c.fy};
}

class DistortionTest : public ::testing::TestWithParam<DistortionCase> {};

TEST_P(DistortionTest, ProjectMatchesOpenCvProjectPoints) {
  const CameraIntrinsics camera = MakeCamera(GetParam().d);
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> depth(0.3, 8.0), angle(-2.0, 2.0), shift(-1.0, 1.0);
  const Pose camera_from_world = Pose::FromRvecTvec({angle(rng) * 0.2, angle(rng) * 0.2, angle(rng)},
                                                    {shift(rng), shift(rng), shift(rng)});
  const Pose world_from_camera = camera_from_world.Inverse();
  std::vector<cv::Point3d> p_in_world;
  std::vector<Eigen::Vector2d> ours;
  for (int i = 0; i < kRandomPoints; ++i) {
    const Eigen::Vector2d xy = RandomInField(camera, rng);
    const double z = depth(rng);
    const Eigen::Vector3d p_in_camera(xy.x() * z, xy.y() * z, z);
    const Eigen::Vector3d w = world_from_camera * p_in_camera;
    p_in_world.emplace_back(w.x(), w.y(), w.z());
    ours.push_back(camera.Project(camera_from_world * w));
  }
  const std::array<double, 9> k = camera.camera_matrix();
  const cv::Mat camera_matrix(3, 3, CV_64F, const_cast<double*>(k.data()));
  const cv::Mat dist(1, kDistortionCoefficients, CV_64F, const_cast<double*>(camera.distortion.data()));
  const Eigen::Vector3d r = camera_from_world.rvec(), t = camera_from_world.tvec();
  std::vector<cv::Point2d> theirs;
  cv::projectPoints(p_in_world, cv::Vec3d(r.x(), r.y(), r.z()), cv::Vec3d(t.x(), t.y(), t.z()), camera_matrix,
                    dist, theirs);
  double worst = 0;
  for (int i = 0; i < kRandomPoints; ++i) {
    worst = std::max(worst, (ours[static_cast<size_t>(i)] - Eigen::Vector2d(theirs[static_cast<size_t>(i)].x,
                                                                            theirs[static_cast<size_t>(i)].y))
                                .lpNorm<Eigen::Infinity>());
  }
  EXPECT_LE(worst, kProjectVsOpenCvTolerance_px);
}

TEST_P(DistortionTest, UndistortInvertsDistort) {
  const CameraIntrinsics camera = MakeCamera(GetParam().d);
  std::mt19937_64 rng(99);
  double worst = 0;
  for (int i = 0; i < kRandomPoints; ++i) {
    const Eigen::Vector2d x = RandomInField(camera, rng);
    worst = std::max(worst, (camera.Undistort(camera.Distort(x)) - x).lpNorm<Eigen::Infinity>());
  }
  EXPECT_LE(worst, kUndistortRoundTripTolerance);
}

TEST_P(DistortionTest, UnprojectIsParallelToThePoint) {
  const CameraIntrinsics camera = MakeCamera(GetParam().d);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> depth(0.1, 50.0);
  double worst = 0;
  for (int i = 0; i < kRandomPoints; ++i) {
    const Eigen::Vector2d xy = RandomInField(camera, rng);
    const double z = depth(rng);
    const Eigen::Vector3d p(xy.x() * z, xy.y() * z, z);
    const Eigen::Vector3d ray = camera.Unproject(camera.Project(p));
    EXPECT_NEAR(ray.norm(), 1.0, kUnitNormTolerance);
    worst = std::max(worst, std::atan2(ray.cross(p.normalized()).norm(), ray.dot(p.normalized())));
  }
  EXPECT_LE(worst, kUnprojectAngleTolerance_rad);
}

TEST_P(DistortionTest, ProjectInvertsUnprojectOverTheImage) {
  const CameraIntrinsics camera = MakeCamera(GetParam().d);
  // Pixels whose ray exists: for k1 = -0.5 the model folds over at a normalised
  // radius of sqrt(2/3) (distorted radius 0.544), inside the image's corners.
  double worst = 0;
  for (double y = -0.5; y <= camera.height_px - 0.5; y += 16) {
    for (double x = -0.5; x <= camera.width_px - 0.5; x += 16) {
      const Eigen::Vector2d pixel(x, y);
      const Eigen::Vector2d n((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy);
      if (GetParam().name == "K1Minus0p5" && n.norm() > 0.5) continue;
      const Eigen::Vector3d ray = camera.Unproject(pixel);
      worst = std::max(worst, (camera.Project(ray) - pixel).lpNorm<Eigen::Infinity>());
    }
  }
  EXPECT_LE(worst, kPixelRoundTripTolerance_px);
}

INSTANTIATE_TEST_SUITE_P(Distortion, DistortionTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<DistortionCase>& param_info) { return param_info.param.name; });

TEST(CameraTest, OpticalAxisProjectsToThePrincipalPoint) {
  for (const DistortionCase& c : Cases()) {
    const CameraIntrinsics camera = MakeCamera(c.d);
    const Eigen::Vector2d pixel = camera.Project({0, 0, 2.5});
    EXPECT_EQ(pixel.x(), camera.cx) << c.name;
    EXPECT_EQ(pixel.y(), camera.cy) << c.name;
    const Eigen::Vector3d axis = camera.Unproject({camera.cx, camera.cy});
    EXPECT_EQ(axis, Eigen::Vector3d(0, 0, 1)) << c.name;
  }
}

TEST(CameraTest, IntegerPixelCoordinatesArePixelCentres) {
  // OpenCV: pixel (0, 0)'s centre is at (0, 0), so with cx = (w - 1) / 2 the
  // optical axis passes through the centre of the image, between the middle
  // two pixels of an even-sized image.
  CameraIntrinsics camera = MakeCamera({});
  camera.cx = (camera.width_px - 1) / 2.0;
  camera.cy = (camera.height_px - 1) / 2.0;
  const Eigen::Vector2d centre = camera.Project({0, 0, 1});
  EXPECT_EQ(centre, Eigen::Vector2d(319.5, 239.5));
  // The top-left pixel's centre is the ray ((0 - cx) / fx, (0 - cy) / fy, 1).
  const Eigen::Vector3d ray = camera.Unproject({0, 0});
  const Eigen::Vector3d expected = Eigen::Vector3d(-camera.cx / camera.fx, -camera.cy / camera.fy, 1).normalized();
  EXPECT_LE((ray - expected).norm(), kUnitNormTolerance);
}

TEST(CameraTest, UnprojectBeyondTheFoldThrowsNamingThePixel) {
  const CameraIntrinsics camera = MakeCamera({-0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  try {
    camera.Unproject({-0.5, -0.5});  // distorted radius 0.77 > 0.544, the fold
    FAIL() << "expected nfp::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pixel (-0.5, -0.5)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(camera.Undistort({0.6, 0}), Error);
}

// --- Pose ---

Eigen::Matrix3d Rodrigues(const Eigen::Vector3d& r) {
  cv::Matx33d m;
  cv::Rodrigues(cv::Vec3d(r.x(), r.y(), r.z()), m);
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = m(i, j);
  return out;
}

struct RvecCase {
  std::string name;
  Eigen::Vector3d rvec;
};

std::vector<RvecCase> RvecCases() {
  const double pi = std::numbers::pi;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  return {{"Zero", Eigen::Vector3d::Zero()},
          {"Tiny", 1e-9 * axis},
          {"Small", 1e-4 * axis},
          {"Generic", 1.3 * axis},
          {"NearPi", (pi - 1e-9) * axis},
          {"Pi", pi * axis},
          {"PiAboutX", Eigen::Vector3d(pi, 0, 0)}};
}

class PoseTest : public ::testing::TestWithParam<RvecCase> {};

TEST_P(PoseTest, RotationMatchesOpenCvRodrigues) {
  const Pose pose = Pose::FromRvecTvec(GetParam().rvec, {1, 2, 3});
  EXPECT_LE((pose.rotation - Rodrigues(GetParam().rvec)).lpNorm<Eigen::Infinity>(), kRotationTolerance);
}

TEST_P(PoseTest, RvecRoundTrip) {
  const Eigen::Vector3d t(0.5, -0.25, 2);
  const Pose pose = Pose::FromRvecTvec(GetParam().rvec, t);
  const Eigen::Vector3d r = pose.rvec();
  EXPECT_NEAR(r.norm(), GetParam().rvec.norm(), kRotationTolerance);
  // At pi, r and -r are the same rotation: compare rotations, not vectors.
  EXPECT_LE((Pose::FromRvecTvec(r, t).rotation - pose.rotation).lpNorm<Eigen::Infinity>(), kRotationTolerance);
  EXPECT_EQ(pose.tvec(), t);
  // cv::Rodrigues gets the angle from acos((trace - 1) / 2), good to ~1e-8 rad
  // only, at small angles; and r is ambiguous in sign at pi.
  if (GetParam().rvec.norm() > 1e-6 && GetParam().rvec.norm() < 3) {
    EXPECT_LE((r - GetParam().rvec).lpNorm<Eigen::Infinity>(), kRotationTolerance);
    cv::Vec3d cv_r;
    cv::Matx33d m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = pose.rotation(i, j);
    cv::Rodrigues(m, cv_r);
    EXPECT_LE((r - Eigen::Vector3d(cv_r[0], cv_r[1], cv_r[2])).lpNorm<Eigen::Infinity>(), kRotationTolerance);
  }
}

INSTANTIATE_TEST_SUITE_P(Rvec, PoseTest, ::testing::ValuesIn(RvecCases()),
                         [](const ::testing::TestParamInfo<RvecCase>& param_info) { return param_info.param.name; });

TEST(PoseTest, InverseAndComposition) {
  const Pose b_from_a = Pose::FromRvecTvec({0.1, -0.7, 0.4}, {1, 2, -3});
  const Pose c_from_b = Pose::FromRvecTvec({-1.2, 0.3, 2.0}, {-0.5, 0.25, 4});
  const Pose c_from_a = c_from_b * b_from_a;
  const Eigen::Vector3d p_in_a(0.3, -1.1, 2.7);
  EXPECT_LE((c_from_a * p_in_a - c_from_b * (b_from_a * p_in_a)).norm(), kRigidTransformTolerance_m);
  EXPECT_LE((b_from_a.Inverse() * (b_from_a * p_in_a) - p_in_a).norm(), kRigidTransformTolerance_m);
  const Pose identity = b_from_a * b_from_a.Inverse();
  EXPECT_LE((identity.rotation - Eigen::Matrix3d::Identity()).lpNorm<Eigen::Infinity>(), kRotationTolerance);
  EXPECT_LE(identity.translation.norm(), kRigidTransformTolerance_m);
  // OpenCV's composeRT agrees.
  cv::Vec3d r3, t3;
  const Eigen::Vector3d r1 = b_from_a.rvec(), r2 = c_from_b.rvec();
  cv::composeRT(cv::Vec3d(r1.x(), r1.y(), r1.z()), cv::Vec3d(1, 2, -3), cv::Vec3d(r2.x(), r2.y(), r2.z()),
                cv::Vec3d(-0.5, 0.25, 4), r3, t3);
  EXPECT_LE((c_from_a.rvec() - Eigen::Vector3d(r3[0], r3[1], r3[2])).norm(), kRotationTolerance);
  EXPECT_LE((c_from_a.tvec() - Eigen::Vector3d(t3[0], t3[1], t3[2])).norm(), kRigidTransformTolerance_m);
}

}  // namespace
}  // namespace nfp::acquisition
