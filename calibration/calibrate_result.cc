// Steps 7-12 of Calibrate(): the chosen model into the Calibration, each
// view's outcome, the covariance, every position's pose (its own, the
// gantry's or a predicted one) and the uncertainty that decides whether the
// calibration is usable.
#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <tuple>

#include "calibrate_internal.h"
#include "nfp/core/error.h"

namespace nfp::calibration::internal {
namespace {

const char* const kGantryNames[kGantrySize] = {
    "azimuth_offset_deg", "elevation_offset_deg", "arm_length_error_m", "mount_offset_x_m", "mount_offset_y_m",
    "mount_offset_z_m",   "mount_tilt_x_deg",     "mount_tilt_y_deg",   "mount_tilt_z_deg"};
// Pixel grid over the image for the projection uncertainty (cells per axis).
constexpr int kUncertaintyGridX = 8, kUncertaintyGridY = 6;

// How far the free poses lie from a fitted gantry's poses, as the covariance
// of a predicted pose (rvec then tvec deltas, WithParameters' convention):
// the mean of d d^T over the positions posed from their own views, so the
// gantry's bias, the rig's jitter and the free poses' own error all count.
struct PredictedPoseScatter {
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int samples = 0;
  double rotation_rms_deg = 0, translation_rms_mm = 0;
};

PredictedPoseScatter PredictedPoseCovariance(const Calibration& c, const acquisition::CaptureManifest& capture,
                                             const std::array<double, kGantrySize>& gantry) {
  PredictedPoseScatter out;
  for (size_t s = 0; s < c.positions.size(); ++s) {
    const PositionCalibration& pc = c.positions[s];
    if (!pc.used || pc.predicted) continue;
    const Pose g = GantryPose(capture.gantry, pc.nominal_angles, gantry);
    const Eigen::Vector3d r = pc.camera_from_luminaire.rvec();
    Eigen::Vector3d rg = g.rvec();
    // The same rotation near angle pi may come with the opposite axis.
    if ((r - rg).norm() > 1.0 && rg.norm() > 0) rg -= 2 * std::numbers::pi * rg.normalized();
    Eigen::Matrix<double, 6, 1> d;
    d << r - rg, pc.camera_from_luminaire.translation - g.translation;
    out.covariance += d * d.transpose();
    out.rotation_rms_deg += d.head<3>().squaredNorm();
    out.translation_rms_mm += d.tail<3>().squaredNorm();
    ++out.samples;
  }
  if (out.samples == 0) return out;
  const double n = out.samples;
  out.covariance /= n;
  // Too few positions for a full 6 x 6 estimate: keep the variances only.
  if (out.samples < 12) out.covariance = Eigen::Matrix<double, 6, 6>(out.covariance.diagonal().asDiagonal());
  out.rotation_rms_deg = std::sqrt(out.rotation_rms_deg / n) * 180.0 / std::numbers::pi;
  out.translation_rms_mm = std::sqrt(out.translation_rms_mm / n) * 1000.0;
  return out;
}

// Projection (pixels, RMS of the 2D displacement) and ray (millimetres,
// lateral, RMS) uncertainty at `distance_m` along rays through a pixel grid,
// per used position (or for the camera alone without positions).
std::pair<double, double> Uncertainty(const Context& ctx, const Rung& r, int width, int height, double distance_m) {
  const CameraIntrinsics cam = CameraOf(r.params, width, height);
  const Covariance& c = r.covariance;
  ceres::AutoDiffCostFunction<internal::ProjectCameraPoint, 2, 3> project_point(
      new internal::ProjectCameraPoint(r.params.intrinsics, r.params.distortion));
  std::vector<int> targets;  // views whose pose the uncertainty includes; -1: the camera alone
  for (int v = 0; v < static_cast<int>(ctx.views.size()); ++v) {
    if (ctx.views[static_cast<size_t>(v)].position) targets.push_back(v);
  }
  if (targets.empty()) targets.push_back(-1);
  double proj = 0, ray = 0;
  int n = 0;
  for (int gy = 0; gy < kUncertaintyGridY; ++gy) {
    for (int gx = 0; gx < kUncertaintyGridX; ++gx) {
      const Eigen::Vector2d pixel((gx + 0.5) / kUncertaintyGridX * width - 0.5,
                                  (gy + 0.5) / kUncertaintyGridY * height - 0.5);
      Eigen::Vector3d dir;
      try {
        dir = cam.Unproject(pixel);
      } catch (const Error&) {
        continue;  // outside the lens model's valid field
      }
      const Eigen::Vector3d x_cam = distance_m * dir;
      // d pixel / d point, and the lateral plane of the ray.
      Eigen::Matrix<double, 2, 3, Eigen::RowMajor> a;
      {
        double px[2];
        double* jac[1] = {a.data()};
        const double* pt[1] = {x_cam.data()};
        project_point.Evaluate(pt, px, jac);
      }
      const Eigen::Vector3d e1 = dir.cross(std::abs(dir.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).normalized();
      const Eigen::Vector3d e2 = dir.cross(e1);
      Eigen::Matrix<double, 3, 2> lateral;
      lateral << e1, e2;
      const Eigen::Matrix2d a_lat_inv = (a * lateral).inverse();
      for (int v : targets) {
        Eigen::Matrix2d var;
        if (v < 0 || UsesPose(ctx.views[static_cast<size_t>(v)], r.model)) {
          std::array<double, kPoseSize> pose{};
          Eigen::Vector3d point = x_cam;
          if (v >= 0) {
            pose = r.params.pose[static_cast<size_t>(v)];
            point = PoseOf(pose).Inverse() * x_cam;
          }
          std::unique_ptr<ceres::CostFunction> f(internal::PoseReprojection::Create(Eigen::Vector2d::Zero(), point));
          Eigen::Matrix<double, 2, 22, Eigen::RowMajor> j;
          Eigen::Matrix<double, 2, 4, Eigen::RowMajor> ji;
          Eigen::Matrix<double, 2, 12, Eigen::RowMajor> jd;
          Eigen::Matrix<double, 2, 6, Eigen::RowMajor> jp;
          double res[2];
          const double* params[3] = {r.params.intrinsics.data(), r.params.distortion.data(), pose.data()};
          double* jacs[3] = {ji.data(), jd.data(), jp.data()};
          f->Evaluate(params, res, jacs);
          j << ji, jd, jp;
          Eigen::Matrix<double, 22, 22> sigma = Eigen::Matrix<double, 22, 22>::Zero();
          sigma.block<16, 16>(0, 0) = c.global.block(0, 0, 16, 16);
          if (v >= 0) {
            sigma.block<6, 6>(16, 16) = c.pose[static_cast<size_t>(v)];
            sigma.block<6, 16>(16, 0) = c.pose_global[static_cast<size_t>(v)].block<6, 16>(0, 0);
            sigma.block<16, 6>(0, 16) = sigma.block<6, 16>(16, 0).transpose();
          }
          var = j * sigma * j.transpose();
        } else {
          const Pose pose = GantryPose(ctx.capture->gantry, ctx.views[static_cast<size_t>(v)].nominal, r.params.gantry);
          std::unique_ptr<ceres::CostFunction> f(internal::GantryReprojection::Create(
              Eigen::Vector2d::Zero(), pose.Inverse() * x_cam, ctx.capture->gantry, ctx.views[static_cast<size_t>(v)].nominal));
          Eigen::Matrix<double, 2, kGlobalAmbient, Eigen::RowMajor> j;
          Eigen::Matrix<double, 2, 4, Eigen::RowMajor> ji;
          Eigen::Matrix<double, 2, 12, Eigen::RowMajor> jd;
          Eigen::Matrix<double, 2, 9, Eigen::RowMajor> jg;
          double res[2];
          const double* params[3] = {r.params.intrinsics.data(), r.params.distortion.data(), r.params.gantry.data()};
          double* jacs[3] = {ji.data(), jd.data(), jg.data()};
          f->Evaluate(params, res, jacs);
          j << ji, jd, jg;
          var = j * c.global * j.transpose();
        }
        proj += var.trace();
        ray += (a_lat_inv * var * a_lat_inv.transpose()).trace();
        ++n;
      }
    }
  }
  if (n == 0) return {std::nan(""), std::nan("")};
  return {std::sqrt(proj / n), 1000.0 * std::sqrt(ray / n)};
}

}  // namespace

// Step 7: the chosen model's camera, gantry and residual statistics into `c`.
void FillModel(const Rung& chosen, const CaptureManifest* capture, int width, int height, Calibration& c) {
  const Params& p = chosen.params;
  c.lens_model = chosen.model.lens;
  c.rig_model = chosen.model.rig;
  c.camera = CameraOf(p, width, height);
  if (capture) c.nominal_gantry = capture->gantry;
  if (c.rig_model == RigModel::kParametricGantry) {
    c.gantry.azimuth_offset_deg = p.gantry[0];
    c.gantry.elevation_offset_deg = p.gantry[1];
    c.gantry.arm_length_error_m = p.gantry[2];
    c.gantry.mount_offset_m = {p.gantry[3], p.gantry[4], p.gantry[5]};
    c.gantry.mount_tilt_deg = {p.gantry[6], p.gantry[7], p.gantry[8]};
  }
  c.observations = chosen.stats.corners;
  c.degrees_of_freedom = chosen.stats.dof();
  c.residual_rms_px = chosen.stats.rms();
  c.residual_sigma_px = chosen.stats.sigma();
}

// Step 8: each input view's outcome under the chosen model (used or not, its
// residual RMS) and the counts.
void FillViewOutcomes(const Context& ctx, const Rung& chosen, const std::vector<int>& view_of_input,
                      CalibrateSummary& summary) {
  for (size_t i = 0; i < summary.views.size(); ++i) {
    ViewOutcome& o = summary.views[i];
    const int j = view_of_input[i];
    o.used = j >= 0;
    if (o.used) {
      o.rms_px = std::sqrt(ViewSquaredResiduals(ctx, chosen.model, chosen.params, j) /
                           (2.0 * static_cast<double>(ctx.views[static_cast<size_t>(j)].points.size())));
      o.reason.clear();
      ++summary.views_used;
    } else {
      ++summary.views_dropped;
    }
  }
}

// Step 9: the global parameters' names and, with a covariance, their
// covariance. Returns each global's index into the ambient vector.
std::vector<int> FillGlobalCovariance(const Rung& chosen, bool have_cov, Calibration& c) {
  std::vector<int> index = {0, 1, 2, 3};
  c.global_names = GlobalParameterNames(c.lens_model, c.rig_model);
  for (int i : FreeDistortionCoefficients(c.lens_model)) index.push_back(kDistortionOffset + i);
  if (c.rig_model == RigModel::kParametricGantry) {
    for (int i = 0; i < kGantrySize; ++i) {
      index.push_back(kGantryOffset + i);
      NFP_CHECK_EQ(c.global_names[index.size() - 1], std::string(kGantryNames[i]));
    }
  }
  NFP_CHECK_EQ(c.global_names.size(), index.size());
  const int ng = static_cast<int>(index.size());
  if (have_cov) {
    c.global_covariance.resize(ng, ng);
    for (int a = 0; a < ng; ++a) {
      for (int b = 0; b < ng; ++b) c.global_covariance(a, b) = chosen.covariance.global(index[static_cast<size_t>(a)], index[static_cast<size_t>(b)]);
    }
  }
  return index;
}

// Step 10: every capture position's pose, in the manifest's order: from its
// own view, from the parametric gantry, or predicted by the gantry fitted
// under free poses (marked predicted; step 11 decides whether to trust it).
// Returns, per position, why a predicted one has no view.
std::vector<std::string> FillPositions(const std::vector<ViewData>& data, const CaptureManifest& capture,
                                       const Rung& chosen, const CheckedViews& checked,
                                       const std::vector<int>& view_of_input, const std::vector<int>& index,
                                       bool have_cov,
                                       const std::optional<std::array<double, kGantrySize>>& gantry_predictor,
                                       const CalibrateSummary& summary, Calibration& c) {
  const Params& p = chosen.params;
  const int ng = static_cast<int>(index.size());
  const size_t np = capture.positions.size();
  std::vector<std::string> unseen_reason(np);
  c.positions.resize(np);
  if (have_cov && c.rig_model == RigModel::kFreePoses) {
    c.pose_covariance.assign(np, Eigen::Matrix<double, 6, 6>::Zero());
    c.pose_global_covariance.assign(np, Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, ng));
  }
  for (size_t s = 0; s < np; ++s) {
    PositionCalibration& pc = c.positions[s];
    pc.index = capture.positions[s].index;
    pc.nominal_angles = capture.positions[s].nominal_angles;
    const int input = checked.view_of_position[s];
    const int j = input >= 0 ? view_of_input[static_cast<size_t>(input)] : -1;
    const std::string why = input < 0 ? "no target view" : summary.views[static_cast<size_t>(input)].reason;
    if (j >= 0) {
      const ViewData& d = data[static_cast<size_t>(j)];
      pc.used = true;
      pc.corners = static_cast<int>(d.points.size());
      pc.rms_px = summary.views[static_cast<size_t>(input)].rms_px;
      if (c.rig_model == RigModel::kFreePoses) {
        pc.camera_from_luminaire = PoseOf(p.pose[static_cast<size_t>(j)]);
        if (have_cov) {
          c.pose_covariance[s] = chosen.covariance.pose[static_cast<size_t>(j)];
          for (int b = 0; b < ng; ++b) {
            c.pose_global_covariance[s].col(b) = chosen.covariance.pose_global[static_cast<size_t>(j)].col(index[static_cast<size_t>(b)]);
          }
        }
      } else {
        pc.camera_from_luminaire = GantryPose(capture.gantry, pc.nominal_angles, p.gantry);
      }
    } else if (c.rig_model == RigModel::kParametricGantry) {
      pc.used = true;
      pc.predicted = true;
      pc.reason = "pose predicted by the parametric gantry (target view not used: " + why + ")";
      pc.camera_from_luminaire = GantryPose(capture.gantry, pc.nominal_angles, p.gantry);
    } else if (gantry_predictor) {
      pc.used = true;
      pc.predicted = true;
      unseen_reason[s] = why;
      pc.reason = "pose predicted by the gantry fitted to the other positions (target view not used: " + why + ")";
      pc.camera_from_luminaire = GantryPose(capture.gantry, pc.nominal_angles, *gantry_predictor);
    } else {
      pc.used = false;
      pc.reason = why;
    }
  }
  return unseen_reason;
}

// Step 11: the poses the free-poses gantry predicted are kept, with the free
// poses' scatter about that gantry as their covariance, if the scatter is
// within max_predicted_scatter_deg; otherwise they are left out. Appends the
// outcome to `choice`.
void TrustPredictedPoses(const CaptureManifest& capture, const std::array<double, kGantrySize>& gantry_predictor,
                         const std::vector<std::string>& unseen_reason, const CalibrateOptions& options, bool have_cov,
                         std::string& choice, Calibration& c) {
  const PredictedPoseScatter scatter = PredictedPoseCovariance(c, capture, gantry_predictor);
  const bool trusted = scatter.samples > 0 && scatter.rotation_rms_deg <= options.max_predicted_scatter_deg;
  int predicted = 0;
  for (size_t s = 0; s < c.positions.size(); ++s) {
    PositionCalibration& pc = c.positions[s];
    if (!pc.predicted) continue;
    ++predicted;
    if (!trusted) {
      pc.used = pc.predicted = false;
      pc.reason = unseen_reason[s];
      continue;
    }
    if (have_cov) c.pose_covariance[s] = scatter.covariance;
  }
  const std::string what = std::to_string(predicted) + " position" + (predicted == 1 ? "" : "s") +
                           " without a usable target view";
  const std::string scatter_text = "free poses scatter about it by " + Fixed(scatter.rotation_rms_deg, 3) + " deg and " +
                                   Fixed(scatter.translation_rms_mm, 2) + " mm RMS";
  const std::string gantry = "the gantry fitted to the " + std::to_string(scatter.samples) + " others";
  choice += trusted ? "; " + what + " posed by " + gantry + " (" + scatter_text + ", taken as their uncertainty)"
                    : "; " + what + " left out: " + gantry + " cannot pose them (" + scatter_text + ", more than " +
                          Fixed(options.max_predicted_scatter_deg, 2) + " deg)";
}

// Step 12: whether the calibration is usable: the final solve converged and,
// with a covariance, every parameter is observable and the focal length and
// principal point are within their limits; then the projection and ray
// uncertainty at the working distance (the arm length, or the views' median).
bool AssessUncertainty(const Context& ctx, const Rung& chosen, const CaptureManifest* capture, int width, int height,
                       Calibration& c, CalibrateSummary& summary) {
  const CalibrateOptions& options = ctx.options;
  const std::vector<ViewData>& data = ctx.views;
  const Params& p = chosen.params;
  bool usable = chosen.stats.converged;
  if (options.compute_covariance) {
    if (!chosen.covariance.ok) {
      usable = false;
      summary.degradations.push_back(
          {DegradationCode::kCovarianceRankDeficient,
           "covariance rank-deficient: some parameters are not observable from these views (all fronto-parallel, or "
           "too few); add views tilted 20-45 degrees"});
    } else {
      const double sfx = std::sqrt(chosen.covariance.global(0, 0)) / p.intrinsics[0];
      const double scx = std::sqrt(chosen.covariance.global(2, 2)), scy = std::sqrt(chosen.covariance.global(3, 3));
      if (!(sfx <= options.max_focal_sigma_rel)) {
        usable = false;
        summary.degradations.push_back({DegradationCode::kFocalUnobservable,
                                        "focal length unobservable: sigma(fx)/fx = " + Fixed(100 * sfx, 3) + " % > " +
                                            Fixed(100 * options.max_focal_sigma_rel, 3) +
                                            " % (views nearly fronto-parallel? add tilted views)"});
      }
      if (!(std::max(scx, scy) <= options.max_principal_sigma_px)) {
        usable = false;
        summary.degradations.push_back({DegradationCode::kPrincipalPointUnobservable,
                                        "principal point unobservable: sigma (" + Fixed(scx, 2) + ", " +
                                            Fixed(scy, 2) + ") px > " + Fixed(options.max_principal_sigma_px, 2) +
                                            " px"});
      }
      double distance = capture ? capture->gantry.arm_length_m : 0;
      if (!capture) {
        std::vector<double> dist;
        for (size_t j = 0; j < data.size(); ++j) {
          Eigen::Vector3d centre = Eigen::Vector3d::Zero();
          for (const auto& b : data[j].board_points) centre += b;
          dist.push_back((PoseOf(p.pose[j]) * (centre / static_cast<double>(data[j].board_points.size()))).norm());
        }
        std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
        distance = dist[dist.size() / 2];
      }
      std::tie(c.projection_sigma_px, c.ray_sigma_mm) = Uncertainty(ctx, chosen, width, height, distance);
    }
  }
  if (!chosen.stats.converged) {
    summary.degradations.push_back(
        {DegradationCode::kNotConverged, "final solve did not converge: " + chosen.stats.termination});
  }
  return usable;
}

}  // namespace nfp::calibration::internal
