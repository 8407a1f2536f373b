// The simulated camera: a pinhole with OpenCV's lens distortion model, and
// rigid poses in OpenCV's conventions.
//
// Pixel coordinates follow OpenCV: integer coordinates are pixel centres,
// (0, 0) is the centre of the top-left pixel, x to the right, y down. The
// camera looks along +z. Distortion is OpenCV's full model, in its order:
// (k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4); the tilt (tau_x, tau_y)
// is not modelled.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace nfp::acquisition {

inline constexpr int kDistortionCoefficients = 12;

struct CameraIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  std::array<double, kDistortionCoefficients> distortion{};  // OpenCV order

  // Pixel of a point in the camera frame (z > 0), with distortion. For z <= 0
  // the result is meaningless (inf or a mirrored pixel, as cv::projectPoints
  // gives): callers cull points behind the camera first. Not checked, as this
  // runs once per ray.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_in_camera) const;
  // Normalised image point (x/z, y/z) after distortion, before fx, fy, cx, cy.
  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted) const;
  // Inverse of Distort by Newton iteration; throws nfp::Error if it does not
  // converge to 1e-12 (a lens model that folds over, outside its valid field).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;
  // Unit ray in the camera frame through pixel (x, y), z > 0. Throws nfp::Error
  // naming the pixel where Undistort fails.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;
  // Throws Unproject's nfp::Error (field "distortion", value the pixel) unless
  // the lens model inverts at the image's corners and edge midpoints and at
  // the principal point's projections onto the edges (opencv #15992: rational
  // models with a root of the denominator inside the image). What readers of
  // intrinsics check, so that a camera they accept unprojects every pixel.
  void CheckInvertibleOverImage() const;
  // Row-major 3x3 camera matrix K.
  std::array<double, 9> camera_matrix() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
};

// A rigid transform b_from_a: p_in_b = rotation * p_in_a + translation.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  Pose operator*(const Pose& a_from_x) const {
    return {rotation * a_from_x.rotation, rotation * a_from_x.translation + translation};
  }
  Pose Inverse() const { return {rotation.transpose(), -(rotation.transpose() * translation)}; }
  // OpenCV's rvec (Rodrigues axis times angle, radians; angle in [0, pi], the
  // sign at exactly pi arbitrary) and tvec (the units of translation).
  Eigen::Vector3d rvec() const;
  const Eigen::Vector3d& tvec() const { return translation; }
  static Pose FromRvecTvec(const Eigen::Vector3d& rvec, const Eigen::Vector3d& tvec);
};

}  // namespace nfp::acquisition
