// The solver's models, templated for Ceres's automatic derivatives: OpenCV's
// 12-coefficient projection (the same expressions, in the same order, as
// acquisition::CameraIntrinsics::Project), rigid poses as (rvec, tvec), the
// parametric gantry (acquisition::TrueCameraFromLuminaire without jitter),
// and the reprojection residuals built from them. Internal to the
// calibration library; tested in solve_model_test.cc.
#pragma once

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <numbers>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/gantry.h"

namespace nfp::calibration::internal {

inline constexpr int kIntrinsicsSize = 4;  // fx, fy, cx, cy (pixels)
inline constexpr int kDistortionSize = acquisition::kDistortionCoefficients;
inline constexpr int kPoseSize = 6;        // rvec (radians), tvec (metres)
// azimuth_offset_deg, elevation_offset_deg, arm_length_error_m,
// mount_offset_{x,y,z}_m, mount_tilt_{x,y,z}_deg (calibration.h's order).
inline constexpr int kGantrySize = 9;

// Pixel of `p_in_camera` (z > 0) through fx fy cx cy and the 12 OpenCV
// coefficients (k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4).
template <typename T>
void ProjectOpenCv(const T* intrinsics, const T* d, const T* p_in_camera, T* pixel) {
  const T x = p_in_camera[0] / p_in_camera[2];
  const T y = p_in_camera[1] / p_in_camera[2];
  const T& k1 = d[0];
  const T& k2 = d[1];
  const T& p1 = d[2];
  const T& p2 = d[3];
  const T& k3 = d[4];
  const T& k4 = d[5];
  const T& k5 = d[6];
  const T& k6 = d[7];
  const T r2 = x * x + y * y;
  const T num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
  const T f = num / den;
  const T xd = x * f + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) + d[8] * r2 + d[9] * r2 * r2;
  const T yd = y * f + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y + d[10] * r2 + d[11] * r2 * r2;
  pixel[0] = intrinsics[0] * xd + intrinsics[2];
  pixel[1] = intrinsics[1] * yd + intrinsics[3];
}

// p_in_b = b_from_a * p_in_a with b_from_a = (rvec, tvec).
template <typename T>
void TransformPoint(const T* pose, const T* p_in_a, T* p_in_b) {
  ceres::AngleAxisRotatePoint(pose, p_in_a, p_in_b);
  p_in_b[0] += pose[3];
  p_in_b[1] += pose[4];
  p_in_b[2] += pose[5];
}

// camera_from_luminaire * p of the parametric gantry: the nominal angles
// (degrees) plus the encoder offsets, on an arm of nominal length plus its
// error, then the camera mount (arm_from_camera: tilt as a rotation vector in
// degrees, offset in metres, both in the arm frame), exactly as
// acquisition::TrueCameraFromLuminaire with zero jitter.
template <typename T>
void GantryCameraFromLuminaire(const acquisition::GantryGeometry& geometry, const acquisition::GantryAngles& nominal,
                               const T* g, const T* p_in_luminaire, T* p_in_camera) {
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  using std::cos;
  using std::sin;
  const T lon = (nominal.longitude_deg + g[0]) * kDegToRad;
  const T lat = (nominal.latitude_deg + g[1]) * kDegToRad;
  const T r = geometry.arm_length_m + g[2];
  const T cl = cos(lat), sl = sin(lat), co = cos(lon), so = sin(lon);
  const T d[3] = {cl * co, cl * so, sl};
  const T east[3] = {-so, co, T(0.0)};
  const T north[3] = {-sl * co, -sl * so, cl};
  // q = p - arm tip (luminaire frame); the arm frame's axes are east, -north, -d.
  T q[3];
  for (int a = 0; a < 3; ++a) q[a] = p_in_luminaire[a] - (geometry.center_in_luminaire_m[a] + r * d[a]);
  const T p_in_arm[3] = {east[0] * q[0] + east[1] * q[1] + east[2] * q[2],
                         -(north[0] * q[0] + north[1] * q[1] + north[2] * q[2]),
                         -(d[0] * q[0] + d[1] * q[1] + d[2] * q[2])};
  // camera_from_arm = arm_from_camera^-1: subtract the offset, rotate by -tilt.
  const T shifted[3] = {p_in_arm[0] - g[3], p_in_arm[1] - g[4], p_in_arm[2] - g[5]};
  const T minus_tilt[3] = {-g[6] * kDegToRad, -g[7] * kDegToRad, -g[8] * kDegToRad};
  ceres::AngleAxisRotatePoint(minus_tilt, shifted, p_in_camera);
}

// Residual (predicted - observed, pixels) of one corner seen through a free
// pose: the point is given in the pose's source frame (the board for an
// intrinsics view, the luminaire for a gantry position with free poses).
struct PoseReprojection {
  PoseReprojection(const Eigen::Vector2d& observed, const Eigen::Vector3d& point) : observed_(observed), point_(point) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* distortion, const T* pose, T* residual) const {
    const T p[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T p_in_camera[3];
    TransformPoint(pose, p, p_in_camera);
    T pixel[2];
    ProjectOpenCv(intrinsics, distortion, p_in_camera, pixel);
    residual[0] = pixel[0] - observed_.x();
    residual[1] = pixel[1] - observed_.y();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, const Eigen::Vector3d& point) {
    return new ceres::AutoDiffCostFunction<PoseReprojection, 2, kIntrinsicsSize, kDistortionSize, kPoseSize>(
        new PoseReprojection(observed, point));
  }

  Eigen::Vector2d observed_;
  Eigen::Vector3d point_;
};

// Residual of one corner (a point in the luminaire frame) seen from a gantry
// position whose pose is the parametric gantry's.
struct GantryReprojection {
  GantryReprojection(const Eigen::Vector2d& observed, const Eigen::Vector3d& point_in_luminaire,
                     const acquisition::GantryGeometry& geometry, const acquisition::GantryAngles& nominal)
      : observed_(observed), point_(point_in_luminaire), geometry_(geometry), nominal_(nominal) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* distortion, const T* gantry, T* residual) const {
    const T p[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T p_in_camera[3];
    GantryCameraFromLuminaire(geometry_, nominal_, gantry, p, p_in_camera);
    T pixel[2];
    ProjectOpenCv(intrinsics, distortion, p_in_camera, pixel);
    residual[0] = pixel[0] - observed_.x();
    residual[1] = pixel[1] - observed_.y();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, const Eigen::Vector3d& point_in_luminaire,
                                     const acquisition::GantryGeometry& geometry,
                                     const acquisition::GantryAngles& nominal) {
    return new ceres::AutoDiffCostFunction<GantryReprojection, 2, kIntrinsicsSize, kDistortionSize, kGantrySize>(
        new GantryReprojection(observed, point_in_luminaire, geometry, nominal));
  }

  Eigen::Vector2d observed_;
  Eigen::Vector3d point_;
  acquisition::GantryGeometry geometry_;
  acquisition::GantryAngles nominal_;
};

// The pixel of a point in the camera frame, as a function of that point
// (for the ray uncertainty: d pixel / d point).
struct ProjectCameraPoint {
  ProjectCameraPoint(const std::array<double, kIntrinsicsSize>& intrinsics,
                     const std::array<double, kDistortionSize>& distortion)
      : intrinsics_(intrinsics), distortion_(distortion) {}

  template <typename T>
  bool operator()(const T* p_in_camera, T* pixel) const {
    T intrinsics[kIntrinsicsSize];
    T distortion[kDistortionSize];
    for (int i = 0; i < kIntrinsicsSize; ++i) intrinsics[i] = T(intrinsics_[i]);
    for (int i = 0; i < kDistortionSize; ++i) distortion[i] = T(distortion_[i]);
    ProjectOpenCv(intrinsics, distortion, p_in_camera, pixel);
    return true;
  }

  std::array<double, kIntrinsicsSize> intrinsics_;
  std::array<double, kDistortionSize> distortion_;
};

}  // namespace nfp::calibration::internal
