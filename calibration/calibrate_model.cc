// The helpers every step of Calibrate() shares (calibrate_internal.h).
#include <ceres/ceres.h>

#include <cmath>

#include "calibrate_internal.h"

namespace nfp::calibration::internal {

bool UsesPose(const ViewData& v, const Model& m) { return !v.position || m.rig == RigModel::kFreePoses; }

// The free parameter count of `m` over `subset` (pose blocks of the views that have one).
int FreeParameters(const Context& ctx, const Model& m, const std::vector<int>& subset) {
  int n = (m.fix_principal_point ? 2 : 4) + static_cast<int>(FreeDistortionCoefficients(m.lens).size());
  bool any_gantry = false;
  for (int v : subset) {
    if (UsesPose(ctx.views[v], m)) n += kPoseSize;
    else any_gantry = true;
  }
  if (any_gantry) n += kGantryFree;
  return n;
}

// Sum of squared residuals (pixels^2) of view `v` under `p`.
double ViewSquaredResiduals(const Context& ctx, const Model& m, const Params& p, int v) {
  const ViewData& view = ctx.views[static_cast<size_t>(v)];
  double ssr = 0;
  for (size_t k = 0; k < view.points.size(); ++k) {
    double r[2];
    if (UsesPose(view, m)) {
      internal::PoseReprojection(view.pixels[k], view.points[k])(p.intrinsics.data(), p.distortion.data(),
                                                                  p.pose[static_cast<size_t>(v)].data(), r);
    } else {
      internal::GantryReprojection(view.pixels[k], view.points[k], ctx.capture->gantry, view.nominal)(
          p.intrinsics.data(), p.distortion.data(), p.gantry.data(), r);
    }
    ssr += r[0] * r[0] + r[1] * r[1];
  }
  return ssr;
}

acquisition::CameraIntrinsics CameraOf(const Params& p, int width, int height) {
  acquisition::CameraIntrinsics c;
  c.width_px = width;
  c.height_px = height;
  c.fx = p.intrinsics[0];
  c.fy = p.intrinsics[1];
  c.cx = p.intrinsics[2];
  c.cy = p.intrinsics[3];
  c.distortion = p.distortion;
  return c;
}

Pose PoseOf(const std::array<double, kPoseSize>& p) {
  return Pose::FromRvecTvec({p[0], p[1], p[2]}, {p[3], p[4], p[5]});
}
std::array<double, kPoseSize> PoseArray(const Pose& pose) {
  const Eigen::Vector3d r = pose.rvec();
  return {r.x(), r.y(), r.z(), pose.translation.x(), pose.translation.y(), pose.translation.z()};
}

Pose GantryPose(const acquisition::GantryGeometry& geometry, const acquisition::GantryAngles& nominal,
                const std::array<double, kGantrySize>& g) {
  acquisition::GantryErrors e;
  e.azimuth_offset_deg = g[0];
  e.elevation_offset_deg = g[1];
  e.arm_length_error_m = g[2];
  e.mount_offset_m = {g[3], g[4], g[5]};
  e.mount_tilt_deg = {g[6], g[7], g[8]};
  e.jitter_deg = {Eigen::Vector2d::Zero()};
  return acquisition::TrueCameraFromLuminaire(geometry, nominal, e, 0);
}

}  // namespace nfp::calibration::internal
