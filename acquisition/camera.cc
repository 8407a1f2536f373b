#include "nfp/acquisition/camera.h"

#include <cmath>
#include <sstream>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// Undistort's Newton iteration stops when the residual |Distort(x) - target|
// (max norm, normalised image units) is below this; camera.h promises 1e-12.
constexpr double kUndistortTolerance = 1e-12;
// Newton converges quadratically from the distorted point for any lens that
// does not fold over; 50 steps with step halving is far more than needed.
constexpr int kUndistortMaxIterations = 50;

struct DistortionTerms {
  Eigen::Vector2d value;
  Eigen::Matrix2d jacobian;  // d value / d undistorted
};

// OpenCV's model (modules/calib3d/src/calibration.cpp, cvProjectPoints2Internal):
//   r2 = x^2 + y^2
//   f  = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
//   xd = x f + 2 p1 x y + p2 (r2 + 2 x^2) + s1 r2 + s2 r2^2
//   yd = y f + p1 (r2 + 2 y^2) + 2 p2 x y + s3 r2 + s4 r2^2

// The rational radial factor f at u, with r2 and f's numerator and
// denominator (Evaluate's Jacobian needs them).
struct Radial {
  double r2, num, den, f;
};
Radial RadialAt(const std::array<double, kDistortionCoefficients>& d, const Eigen::Vector2d& u) {
  const double k1 = d[0], k2 = d[1], k3 = d[4], k4 = d[5], k5 = d[6], k6 = d[7];
  Radial r;
  r.r2 = u.x() * u.x() + u.y() * u.y();
  r.num = 1 + r.r2 * (k1 + r.r2 * (k2 + r.r2 * k3));
  r.den = 1 + r.r2 * (k4 + r.r2 * (k5 + r.r2 * k6));
  r.f = r.num / r.den;
  return r;
}

// The distorted point (xd, yd) above.
Eigen::Vector2d DistortedAt(const std::array<double, kDistortionCoefficients>& d, const Eigen::Vector2d& u,
                            const Radial& radial) {
  const double p1 = d[2], p2 = d[3], s1 = d[8], s2 = d[9], s3 = d[10], s4 = d[11];
  const double x = u.x(), y = u.y(), r2 = radial.r2, f = radial.f;
  return {x * f + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r2 * r2,
          y * f + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + s3 * r2 + s4 * r2 * r2};
}

DistortionTerms Evaluate(const std::array<double, kDistortionCoefficients>& d, const Eigen::Vector2d& u) {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4], k4 = d[5], k5 = d[6], k6 = d[7];
  const double s1 = d[8], s2 = d[9], s3 = d[10], s4 = d[11];
  const Radial radial = RadialAt(d, u);
  const double x = u.x(), y = u.y(), r2 = radial.r2, num = radial.num, den = radial.den, f = radial.f;
  const double dnum = k1 + r2 * (2 * k2 + r2 * 3 * k3);
  const double dden = k4 + r2 * (2 * k5 + r2 * 3 * k6);
  const double df_dr2 = (dnum * den - num * dden) / (den * den);
  const double prism_x = s1 + 2 * s2 * r2;  // d(s1 r2 + s2 r2^2) / d r2
  const double prism_y = s3 + 2 * s4 * r2;
  DistortionTerms t;
  t.value = DistortedAt(d, u, radial);
  t.jacobian(0, 0) = f + 2 * x * x * df_dr2 + 2 * p1 * y + 6 * p2 * x + 2 * x * prism_x;
  t.jacobian(0, 1) = 2 * x * y * df_dr2 + 2 * p1 * x + 2 * p2 * y + 2 * y * prism_x;
  t.jacobian(1, 0) = 2 * x * y * df_dr2 + 2 * p1 * x + 2 * p2 * y + 2 * x * prism_y;
  t.jacobian(1, 1) = f + 2 * y * y * df_dr2 + 6 * p1 * y + 2 * p2 * x + 2 * y * prism_y;
  return t;
}

// A solution a real lens forms: the model preserves orientation there and
// does not turn the image over (both eigenvalues of J negative, det > 0, is a
// point beyond the fold mapped back through the centre, e.g. k1 < 0 at large r).
bool IsPhysical(const Eigen::Matrix2d& jacobian) {
  return jacobian.determinant() > 0 && jacobian.trace() > 0;
}

// Newton's method with step halving. Returns false if it does not reach
// kUndistortTolerance, or if it lands where the model folds over (see IsPhysical).
bool SolveUndistort(const std::array<double, kDistortionCoefficients>& d, const Eigen::Vector2d& target,
                    Eigen::Vector2d& x) {
  x = target;
  DistortionTerms t = Evaluate(d, x);
  double residual = (t.value - target).lpNorm<Eigen::Infinity>();
  for (int i = 0; i < kUndistortMaxIterations; ++i) {
    if (!std::isfinite(residual)) return false;
    if (residual <= kUndistortTolerance) {
      // One more step costs little and takes the error in x well below the tolerance.
      const Eigen::Vector2d polished = x - t.jacobian.inverse() * (t.value - target);
      if (std::isfinite(polished.x()) && std::isfinite(polished.y())) x = polished;
      return IsPhysical(t.jacobian);
    }
    const double det = t.jacobian.determinant();
    if (!(std::abs(det) > 0) || !std::isfinite(det)) return false;
    const Eigen::Vector2d step = t.jacobian.inverse() * (t.value - target);
    double scale = 1;
    for (int halving = 0; halving < 30; ++halving, scale *= 0.5) {
      const Eigen::Vector2d trial = x - scale * step;
      const DistortionTerms tt = Evaluate(d, trial);
      const double r = (tt.value - target).lpNorm<Eigen::Infinity>();
      if (std::isfinite(r) && r < residual) {
        x = trial;
        t = tt;
        residual = r;
        break;
      }
      if (halving == 29) return false;
    }
  }
  return residual <= kUndistortTolerance && IsPhysical(t.jacobian);
}

std::string PointText(const Eigen::Vector2d& p) {
  std::ostringstream out;
  out.precision(17);
  out << "(" << p.x() << ", " << p.y() << ")";
  return out.str();
}

}  // namespace

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& undistorted) const {
  // Evaluate's value alone, by the same functions (so the same bits): every
  // projection (the resampler's depth sweep above all) comes here, and the
  // Jacobian with its division would double the cost.
  return DistortedAt(distortion, undistorted, RadialAt(distortion, undistorted));
}

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& p_in_camera) const {
  const Eigen::Vector2d xd = Distort(p_in_camera.head<2>() / p_in_camera.z());
  return {fx * xd.x() + cx, fy * xd.y() + cy};
}

Eigen::Vector2d CameraIntrinsics::Undistort(const Eigen::Vector2d& distorted) const {
  Eigen::Vector2d x;
  if (!SolveUndistort(distortion, distorted, x)) {
    throw Error({.field = "distortion",
                 .value = "normalised point " + PointText(distorted),
                 .rule = "lens model cannot be inverted to 1e-12 here (it folds over, outside its valid field)"});
  }
  return x;
}

Eigen::Vector3d CameraIntrinsics::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
  Eigen::Vector2d x;
  if (!SolveUndistort(distortion, distorted, x)) {
    throw Error({.field = "distortion",
                 .value = "pixel " + PointText(pixel),
                 .rule = "lens model cannot be inverted to 1e-12 here (it folds over, outside its valid field)"});
  }
  return Eigen::Vector3d(x.x(), x.y(), 1).normalized();
}

void CameraIntrinsics::CheckInvertibleOverImage() const {
  const double w = width_px - 0.5, h = height_px - 0.5;
  const Eigen::Vector2d border[] = {{-0.5, -0.5}, {w, -0.5}, {-0.5, h}, {w, h},
                                    {cx, -0.5},   {cx, h},   {-0.5, cy}, {w, cy}};
  for (const Eigen::Vector2d& pixel : border) (void)Unproject(pixel);
}

Eigen::Vector3d Pose::rvec() const {
  // Eigen goes through a quaternion, which stays accurate near 0 and near pi
  // (where the axis from the antisymmetric part of R is lost).
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle();
}

Pose Pose::FromRvecTvec(const Eigen::Vector3d& rvec, const Eigen::Vector3d& tvec) {
  const double angle = rvec.norm();
  Pose pose;
  pose.translation = tvec;
  if (angle > 0) pose.rotation = Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
  return pose;
}

}  // namespace nfp::acquisition
