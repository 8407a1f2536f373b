#include "nfp/calibration/calibrate.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <map>
#include <memory>
#include <optional>
#include <thread>
#include <tuple>

#include "nfp/core/error.h"
#include "solve_model.h"

namespace nfp::calibration {
namespace {

using acquisition::CameraIntrinsics;
using acquisition::CaptureManifest;
using acquisition::Pose;
using internal::kDistortionSize;
using internal::kGantrySize;
using internal::kIntrinsicsSize;
using internal::kPoseSize;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Ambient global vector: intrinsics, the 12 coefficients, the gantry's 9.
constexpr int kGlobalAmbient = kIntrinsicsSize + kDistortionSize + kGantrySize;
constexpr int kDistortionOffset = kIntrinsicsSize;
constexpr int kGantryOffset = kIntrinsicsSize + kDistortionSize;
// The parametric gantry's entries held at zero (see calibrate.h): elevation
// offset and arm length error are exactly absorbed by the camera mount.
const std::vector<int> kGantryHeld = {1, 2};
constexpr int kGantryFree = kGantrySize - 2;
const char* const kGantryNames[kGantrySize] = {
    "azimuth_offset_deg", "elevation_offset_deg", "arm_length_error_m", "mount_offset_x_m", "mount_offset_y_m",
    "mount_offset_z_m",   "mount_tilt_x_deg",     "mount_tilt_y_deg",   "mount_tilt_z_deg"};
// Pixel grid over the image for the projection uncertainty (cells per axis).
constexpr int kUncertaintyGridX = 8, kUncertaintyGridY = 6;
// Ceres stopping tolerances: far below what the noise moves (the Monte Carlo
// test compares standard deviations of 1e-4 relative), so the solver's own
// error never shows.
constexpr double kFunctionTolerance = 1e-12;
constexpr double kParameterTolerance = 1e-12;
constexpr double kGradientTolerance = 1e-14;
// A parametric gantry needs positions at two latitudes at least (on one ring
// the azimuth offset is a fixed transform in the arm frame, like the mount).
constexpr double kDistinctLatitudeDeg = 1.0;

struct Model {
  LensModel lens = LensModel::kNone;
  RigModel rig = RigModel::kFreePoses;
  bool fix_principal_point = false;
};

// One used view, prepared for the solver.
struct ViewData {
  int input = 0;                       // index into the input views
  bool position = false;               // a gantry position (else an intrinsics view)
  int slot = -1;                       // position: index into CaptureManifest::positions
  acquisition::GantryAngles nominal;   // position: encoder angles
  std::vector<Eigen::Vector3d> board_points;
  std::vector<Eigen::Vector3d> points;  // in the pose's source frame: board (intrinsics) or luminaire (position)
  std::vector<Eigen::Vector2d> pixels;
};

struct Params {
  std::array<double, kIntrinsicsSize> intrinsics{};
  std::array<double, kDistortionSize> distortion{};
  std::array<double, kGantrySize> gantry{};
  std::vector<std::array<double, kPoseSize>> pose;  // per ViewData: camera_from_board or camera_from_luminaire
};

struct Covariance {
  bool ok = false;
  Eigen::MatrixXd global = Eigen::MatrixXd::Zero(kGlobalAmbient, kGlobalAmbient);  // scaled by sigma^2
  std::vector<Eigen::Matrix<double, 6, 6>> pose;                         // per ViewData (positions, free poses)
  std::vector<Eigen::Matrix<double, 6, kGlobalAmbient>> pose_global;
};

struct Stats {
  double ssr = 0;     // sum of squared residuals (pixels^2), not robustified
  int corners = 0;
  int free_parameters = 0;
  std::string termination;
  bool converged = false;
  double rms() const { return corners > 0 ? std::sqrt(ssr / (2.0 * corners)) : std::nan(""); }
  int dof() const { return 2 * corners - free_parameters; }
  double sigma() const { return dof() > 0 ? std::sqrt(ssr / dof()) : std::nan(""); }
};

struct Context {
  const std::vector<ViewData>& views;
  const CaptureManifest* capture;
  const CalibrateOptions& options;
  int threads;
  int solves = 0;
};

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << v;
  return out.str();
}

bool UsesPose(const ViewData& v, const Model& m) { return !v.position || m.rig == RigModel::kFreePoses; }

ceres::LinearSolverType CeresSolver(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseSchur: return ceres::DENSE_SCHUR;
    case LinearSolver::kSparseSchur: return ceres::SPARSE_SCHUR;
    case LinearSolver::kIterativeSchur: return ceres::ITERATIVE_SCHUR;
    case LinearSolver::kSparseNormalCholesky: return ceres::SPARSE_NORMAL_CHOLESKY;
  }
  return ceres::SPARSE_SCHUR;
}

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

// The bundle-adjustment problem over `subset` of the views. Parameter blocks
// point into `params`, which must outlive it.
class Bundle {
 public:
  Bundle(Context& ctx, const Model& m, Params& params, const std::vector<int>& subset, bool global_fixed)
      : ctx_(ctx), model_(m), params_(params), subset_(subset), global_fixed_(global_fixed) {
    ceres::LossFunction* loss = new ceres::HuberLoss(ctx.options.robust_loss_scale_px);
    double* intr = params.intrinsics.data();
    double* dist = params.distortion.data();
    double* gantry = params.gantry.data();
    for (int v : subset) {
      const ViewData& view = ctx.views[static_cast<size_t>(v)];
      for (size_t k = 0; k < view.points.size(); ++k) {
        if (UsesPose(view, m)) {
          residuals_[v].push_back(problem_.AddResidualBlock(
              internal::PoseReprojection::Create(view.pixels[k], view.points[k]), loss, intr, dist,
              params.pose[static_cast<size_t>(v)].data()));
        } else {
          has_gantry_ = true;
          problem_.AddResidualBlock(internal::GantryReprojection::Create(view.pixels[k], view.points[k],
                                                                         ctx.capture->gantry, view.nominal),
                                    loss, intr, dist, gantry);
        }
      }
    }
    if (global_fixed) {
      problem_.SetParameterBlockConstant(intr);
      problem_.SetParameterBlockConstant(dist);
      if (has_gantry_) problem_.SetParameterBlockConstant(gantry);
      return;
    }
    if (m.fix_principal_point) problem_.SetManifold(intr, new ceres::SubsetManifold(kIntrinsicsSize, {2, 3}));
    const std::vector<int> free = FreeDistortionCoefficients(m.lens);
    if (free.empty()) {
      problem_.SetParameterBlockConstant(dist);
    } else if (static_cast<int>(free.size()) < kDistortionSize) {
      std::vector<int> held;
      for (int i = 0; i < kDistortionSize; ++i) {
        if (std::find(free.begin(), free.end(), i) == free.end()) held.push_back(i);
      }
      problem_.SetManifold(dist, new ceres::SubsetManifold(kDistortionSize, held));
    }
    if (has_gantry_) problem_.SetManifold(gantry, new ceres::SubsetManifold(kGantrySize, kGantryHeld));
  }

  Stats Solve() {
    ceres::Solver::Options o;
    const bool poses = problem_.NumParameterBlocks() > 3;
    o.linear_solver_type = poses ? CeresSolver(ctx_.options.linear_solver) : ceres::DENSE_QR;
    // Poses alone (the model held): the normal equations are block diagonal,
    // which sparse Cholesky factors in time linear in the poses.
    if (poses && global_fixed_) o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    o.max_num_iterations = ctx_.options.max_iterations;
    o.function_tolerance = kFunctionTolerance;
    o.parameter_tolerance = kParameterTolerance;
    o.gradient_tolerance = kGradientTolerance;
    o.num_threads = ctx_.threads;
    o.logging_type = ceres::SILENT;
    ceres::Solver::Summary s;
    ceres::Solve(o, &problem_, &s);
    ++ctx_.solves;
    Stats st = Evaluate();
    st.termination = ceres::TerminationTypeToString(s.termination_type);
    st.converged = s.termination_type == ceres::CONVERGENCE || s.termination_type == ceres::NO_CONVERGENCE;
    if (s.termination_type == ceres::NO_CONVERGENCE) st.termination += " (iteration limit)";
    st.converged = st.converged && std::isfinite(st.ssr);
    return st;
  }

  Stats Evaluate() const {
    Stats st;
    for (int v : subset_) {
      st.ssr += ViewSsr(v);
      st.corners += static_cast<int>(ctx_.views[static_cast<size_t>(v)].points.size());
    }
    st.free_parameters = FreeParameters(ctx_, model_, subset_);
    return st;
  }

  double ViewSsr(int v) const { return ViewSquaredResiduals(ctx_, model_, params_, v); }

  // The covariance (see calibration.h), scaled by sigma2. Ceres computes the
  // global blocks (its QR factors the whole Jacobian, so a rank deficiency
  // anywhere still fails); each position's pose blocks then follow from the
  // block inverse of the normal equations H = [V W; W^T U], V block diagonal
  // over the poses: cov(p_i, g) = -V_i^-1 W_i cov(g, g) and cov(p_i, p_i) =
  // V_i^-1 + V_i^-1 W_i cov(g, g) W_i^T V_i^-1. Asking Ceres for the pose
  // blocks too costs one back-substitution per pose column: quadratic in the
  // positions (issue 16).
  Covariance ComputeCovariance(double sigma2) {
    Covariance c;
    ceres::Covariance::Options o;
    o.algorithm_type = ceres::SPARSE_QR;
    o.num_threads = ctx_.threads;
    ceres::Covariance cov(o);
    double* intr = params_.intrinsics.data();
    double* dist = params_.distortion.data();
    double* gantry = params_.gantry.data();
    std::vector<std::pair<const double*, const double*>> pairs = {{intr, intr}, {intr, dist}, {dist, dist}};
    if (has_gantry_) {
      pairs.insert(pairs.end(), {{intr, gantry}, {dist, gantry}, {gantry, gantry}});
    }
    c.pose.assign(ctx_.views.size(), Eigen::Matrix<double, 6, 6>::Zero());
    c.pose_global.assign(ctx_.views.size(), Eigen::Matrix<double, 6, kGlobalAmbient>::Zero());
    if (!cov.Compute(pairs, &problem_)) return c;
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    auto block = [&](const double* a, int na, const double* b, int nb) {
      RowMajor m(na, nb);
      NFP_CHECK(cov.GetCovarianceBlock(a, b, m.data()));
      return Eigen::MatrixXd(m);
    };
    c.global.block(0, 0, 4, 4) = block(intr, 4, intr, 4);
    c.global.block(0, kDistortionOffset, 4, 12) = block(intr, 4, dist, 12);
    c.global.block(kDistortionOffset, 0, 12, 4) = c.global.block(0, kDistortionOffset, 4, 12).transpose();
    c.global.block(kDistortionOffset, kDistortionOffset, 12, 12) = block(dist, 12, dist, 12);
    if (has_gantry_) {
      c.global.block(0, kGantryOffset, 4, 9) = block(intr, 4, gantry, 9);
      c.global.block(kDistortionOffset, kGantryOffset, 12, 9) = block(dist, 12, gantry, 9);
      c.global.block(kGantryOffset, 0, 9, 16) = c.global.block(0, kGantryOffset, 16, 9).transpose();
      c.global.block(kGantryOffset, kGantryOffset, 9, 9) = block(gantry, 9, gantry, 9);
    }
    if (!PoseCovariances(c)) return c;
    c.global *= sigma2;
    for (auto& p : c.pose) p *= sigma2;
    for (auto& p : c.pose_global) p *= sigma2;
    c.ok = c.global.allFinite();
    return c;
  }

 private:
  // ComputeCovariance's pose blocks from the unscaled global ones in `c`
  // (see there). False if a pose's own normal matrix is singular.
  bool PoseCovariances(Covariance& c) const {
    // The globals' tangent coordinates (SubsetManifold: the free entries in
    // ascending order) as ambient indices.
    std::vector<int> tangent = {0, 1};
    if (!model_.fix_principal_point) tangent.insert(tangent.end(), {2, 3});
    const int intrinsics_tangent = static_cast<int>(tangent.size());
    std::vector<int> free = FreeDistortionCoefficients(model_.lens);
    std::sort(free.begin(), free.end());
    for (int i : free) tangent.push_back(kDistortionOffset + i);
    const int nt = static_cast<int>(tangent.size());
    const int distortion_tangent = nt - intrinsics_tangent;
    Eigen::MatrixXd global(nt, nt);
    for (int a = 0; a < nt; ++a) {
      for (int b = 0; b < nt; ++b) global(a, b) = c.global(tangent[static_cast<size_t>(a)], tangent[static_cast<size_t>(b)]);
    }
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    RowMajor j_intrinsics(2, intrinsics_tangent), j_distortion(2, std::max(distortion_tangent, 1));
    Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor> j_pose;
    Eigen::MatrixXd j_global(2, nt);
    for (const auto& [v, ids] : residuals_) {
      if (!ctx_.views[static_cast<size_t>(v)].position || model_.rig != RigModel::kFreePoses) continue;
      Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::MatrixXd coupling = Eigen::MatrixXd::Zero(6, nt);
      for (ceres::ResidualBlockId id : ids) {
        double cost = 0, residual[2];
        double* jacobians[3] = {j_intrinsics.data(), distortion_tangent > 0 ? j_distortion.data() : nullptr,
                                j_pose.data()};
        if (!problem_.EvaluateResidualBlock(id, true, &cost, residual, jacobians)) return false;
        j_global.leftCols(intrinsics_tangent) = j_intrinsics;
        if (distortion_tangent > 0) j_global.rightCols(distortion_tangent) = j_distortion.leftCols(distortion_tangent);
        normal += j_pose.transpose() * j_pose;
        coupling += j_pose.transpose() * j_global;
      }
      const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(normal);
      if (llt.info() != Eigen::Success) return false;
      const Eigen::MatrixXd x = llt.solve(coupling);  // V_i^-1 W_i
      const Eigen::Matrix<double, 6, 6> v_inv = llt.solve(Eigen::Matrix<double, 6, 6>::Identity());
      c.pose[static_cast<size_t>(v)] = v_inv + x * global * x.transpose();
      const Eigen::MatrixXd cross = -x * global;
      for (int a = 0; a < nt; ++a) c.pose_global[static_cast<size_t>(v)].col(tangent[static_cast<size_t>(a)]) = cross.col(a);
    }
    return true;
  }

  Context& ctx_;
  Model model_;
  Params& params_;
  std::vector<int> subset_;
  bool global_fixed_ = false;
  ceres::Problem problem_;
  std::map<int, std::vector<ceres::ResidualBlockId>> residuals_;  // per view with a pose
  bool has_gantry_ = false;
};

std::vector<int> AllViews(const Context& ctx) {
  std::vector<int> all(ctx.views.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return all;
}

int FoldCount(const Context& ctx) {
  const int k = ctx.options.holdout_folds;
  return std::min<int>(k, static_cast<int>(ctx.views.size()));
}

// Held-out RMS of `m` by k-fold over views, starting every fold from `start`.
double HoldoutRms(Context& ctx, const Model& m, const Params& start) {
  const int k = FoldCount(ctx);
  if (k < 2) return std::nan("");
  double ssr = 0;
  int corners = 0;
  for (int f = 0; f < k; ++f) {
    std::vector<int> train, test;
    for (int v = 0; v < static_cast<int>(ctx.views.size()); ++v) (v % k == f ? test : train).push_back(v);
    Params p = start;
    {
      Bundle b(ctx, m, p, train, false);
      b.Solve();
    }
    // The held-out views' own poses, refit with the fold's model held: the
    // poses are independent given the model, so one joint solve finds each
    // view's optimum, and the solve count stays independent of the views.
    std::vector<int> refit;
    for (int v : test) {
      if (UsesPose(ctx.views[static_cast<size_t>(v)], m)) refit.push_back(v);
    }
    if (!refit.empty()) {
      Bundle b(ctx, m, p, refit, true);
      b.Solve();
    }
    for (int v : test) {
      ssr += ViewSquaredResiduals(ctx, m, p, v);
      corners += static_cast<int>(ctx.views[static_cast<size_t>(v)].points.size());
    }
  }
  return std::sqrt(ssr / (2.0 * corners));
}

// Whether the parametric gantry can be identified from the used positions.
std::string ParametricGantryObstacle(const Context& ctx) {
  if (ctx.capture == nullptr) return "no capture";
  std::vector<double> lats;
  for (const ViewData& v : ctx.views) {
    if (v.position) lats.push_back(v.nominal.latitude_deg);
  }
  if (lats.size() < 3) return "fewer than 3 positions seen";
  const auto [lo, hi] = std::minmax_element(lats.begin(), lats.end());
  if (*hi - *lo < kDistinctLatitudeDeg) return "all positions at one latitude (azimuth offset not observable)";
  return "";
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

// One rung as fitted on all views.
struct Rung {
  Model model;
  Params params;
  Stats stats;
  Covariance covariance;
  ModelScore score;
};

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

// Fits `r` on all views from r.params: solve, covariance, held-out score.
void FitRung(Context& ctx, Rung& r) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<int> all = AllViews(ctx);
  {
    Bundle b(ctx, r.model, r.params, all, false);
    r.stats = b.Solve();
    if (ctx.options.compute_covariance && r.stats.converged) {
      const double sigma = r.stats.sigma();
      r.covariance = b.ComputeCovariance(sigma * sigma);
    }
  }
  r.score.lens = r.model.lens;
  r.score.rig = r.model.rig;
  r.score.parameters = (r.model.fix_principal_point ? 2 : 4) + static_cast<int>(FreeDistortionCoefficients(r.model.lens).size()) +
                       (r.model.rig == RigModel::kParametricGantry ? kGantryFree : 0);
  r.score.train_rms_px = r.stats.rms();
  if (r.stats.converged && FoldCount(ctx) >= 2) r.score.holdout_rms_px = HoldoutRms(ctx, r.model, r.params);
  r.score.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The score a rung is compared on: held-out RMS, or training RMS without folds.
double Score(const ModelScore& s) { return std::isfinite(s.holdout_rms_px) ? s.holdout_rms_px : s.train_rms_px; }

// min over `coefficients` of |value| / sigma (ambient distortion indices); NaN without covariance.
double MinSignificance(const Rung& r, const std::vector<int>& coefficients) {
  if (!r.covariance.ok || coefficients.empty()) return std::nan("");
  double m = std::numeric_limits<double>::infinity();
  for (int i : coefficients) {
    const double var = r.covariance.global(kDistortionOffset + i, kDistortionOffset + i);
    m = std::min(m, std::abs(r.params.distortion[static_cast<size_t>(i)]) / std::sqrt(std::max(var, 0.0)));
  }
  return m;
}

std::string Percent(double now, double before) { return Fixed(100.0 * (now / before - 1.0), 1) + " %"; }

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

[[noreturn]] void ViewError(const ViewObservations& v, size_t i, const std::string& field, const std::string& value,
                            const std::string& rule) {
  throw Error({.file = v.image.empty() ? "view " + std::to_string(i) : v.image, .field = field, .value = value,
               .rule = rule});
}


// Monotonicity check: directions from the principal point, and steps of
// 1/200 of the way to the border along each, out to four times that
// undistorted (a barrel lens reaches the border from further out).
constexpr int kMonotonicDirections = 64;
constexpr int kMonotonicStepsPerRadius = 200;
constexpr int kMonotonicMaxRadii = 4;

// Normalised distance from the principal point to the image border
// (OpenCV's pixel edges, -0.5 and size - 0.5) along the unit direction u.
double BorderRadius(const acquisition::CameraIntrinsics& c, const Eigen::Vector2d& u) {
  const double x_lo = (-0.5 - c.cx) / c.fx, x_hi = (c.width_px - 0.5 - c.cx) / c.fx;
  const double y_lo = (-0.5 - c.cy) / c.fy, y_hi = (c.height_px - 0.5 - c.cy) / c.fy;
  double t = std::numeric_limits<double>::infinity();
  if (u.x() > 0) t = std::min(t, x_hi / u.x());
  if (u.x() < 0) t = std::min(t, x_lo / u.x());
  if (u.y() > 0) t = std::min(t, y_hi / u.y());
  if (u.y() < 0) t = std::min(t, y_lo / u.y());
  return t;
}

int DirectionBin(const Eigen::Vector2d& q) {
  const double a = std::atan2(q.y(), q.x());
  const int bin = static_cast<int>(std::floor((a < 0 ? a + 2 * std::numbers::pi : a) / (2 * std::numbers::pi) * kMonotonicDirections));
  return std::clamp(bin, 0, kMonotonicDirections - 1);
}

// Per direction bin (kMonotonicDirections from +x, as atan2): the fraction
// of the way to the border out to which the lens is radially monotonic.
std::vector<double> MonotonicReach(const acquisition::CameraIntrinsics& camera) {
  std::vector<double> out(kMonotonicDirections, 1.0);
  for (int k = 0; k < kMonotonicDirections; ++k) {
    const double angle = 2 * std::numbers::pi * (k + 0.5) / kMonotonicDirections;
    const Eigen::Vector2d u(std::cos(angle), std::sin(angle));
    const double border = BorderRadius(camera, u);
    if (!(border > 0)) continue;
    double last = 0, reached = 0;
    for (int i = 1; i <= kMonotonicStepsPerRadius * kMonotonicMaxRadii; ++i) {
      const double rd = camera.Distort(u * (border * i / kMonotonicStepsPerRadius)).norm();
      if (!std::isfinite(rd) || !(rd > last)) break;
      last = rd;
      reached = std::min(rd, border);
      if (rd >= border) break;
    }
    out[static_cast<size_t>(k)] = reached / border;
  }
  return out;
}

// Per direction bin: how far out the observed corners reach, as a fraction
// of the way from the principal point to the border.
std::vector<double> ObservedReach(const std::vector<ViewData>& views, const acquisition::CameraIntrinsics& c) {
  std::vector<double> out(kMonotonicDirections, 0.0);
  for (const ViewData& v : views) {
    for (const Eigen::Vector2d& p : v.pixels) {
      const Eigen::Vector2d q((p.x() - c.cx) / c.fx, (p.y() - c.cy) / c.fy);
      const double r = q.norm();
      if (!(r > 0)) continue;
      double& o = out[static_cast<size_t>(DirectionBin(q))];
      o = std::max(o, r / BorderRadius(c, q / r));
    }
  }
  return out;
}

}  // namespace

std::string LinearSolverName(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseSchur: return "dense_schur";
    case LinearSolver::kSparseSchur: return "sparse_schur";
    case LinearSolver::kIterativeSchur: return "iterative_schur";
    case LinearSolver::kSparseNormalCholesky: return "sparse_normal_cholesky";
  }
  return "?";
}

LinearSolver ParseLinearSolver(const std::string& name) {
  for (LinearSolver s : {LinearSolver::kDenseSchur, LinearSolver::kSparseSchur, LinearSolver::kIterativeSchur,
                         LinearSolver::kSparseNormalCholesky}) {
    if (LinearSolverName(s) == name) return s;
  }
  throw Error({.field = "linear_solver", .value = name,
               .rule = "must be one of dense_schur, sparse_schur, iterative_schur, sparse_normal_cholesky"});
}

void CalibrateOptions::Validate() const {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    std::ostringstream v;
    v << value;
    throw Error({.section = "CalibrateOptions", .field = field, .value = v.str(), .rule = rule});
  };
  if (holdout_folds != 0 && holdout_folds < 2) fail("holdout_folds", holdout_folds, "must be 0 (none) or >= 2");
  if (!(robust_loss_scale_px > 0) || !std::isfinite(robust_loss_scale_px))
    fail("robust_loss_scale_px", robust_loss_scale_px, "must be finite and > 0");
  if (!(ladder_margin >= 0 && ladder_margin < 1)) fail("ladder_margin", ladder_margin, "must be in [0, 1)");
  if (!(min_significance >= 0) || !std::isfinite(min_significance))
    fail("min_significance", min_significance, "must be finite and >= 0");
  if (ladder_patience < 1) fail("ladder_patience", ladder_patience, "must be >= 1");
  if (!(rig_margin >= 0) || !std::isfinite(rig_margin)) fail("rig_margin", rig_margin, "must be finite and >= 0");
  if (min_corners_per_view < 4) fail("min_corners_per_view", min_corners_per_view, "must be >= 4 (a pose needs 4 points)");
  if (!(max_predicted_scatter_deg >= 0) || !std::isfinite(max_predicted_scatter_deg))
    fail("max_predicted_scatter_deg", max_predicted_scatter_deg, "must be finite and >= 0");
  if (!(max_view_tilt_deg > 0 && max_view_tilt_deg <= 90))
    fail("max_view_tilt_deg", max_view_tilt_deg, "must be in (0, 90]");
  if (!(max_focal_sigma_rel > 0)) fail("max_focal_sigma_rel", max_focal_sigma_rel, "must be > 0");
  if (!(max_principal_sigma_px > 0)) fail("max_principal_sigma_px", max_principal_sigma_px, "must be > 0");
  if (max_iterations < 1) fail("max_iterations", max_iterations, "must be >= 1");
  if (threads < 0) fail("threads", threads, "must be >= 0");
  if (holdout_folds == 0 && (!lens || !rig))
    fail("holdout_folds", 0, "0 (no held-out scores) needs a fixed lens and rig model");
}

double MonotonicFraction(const acquisition::CameraIntrinsics& camera) {
  const std::vector<double> reach = MonotonicReach(camera);
  return *std::min_element(reach.begin(), reach.end());
}

bool DistortionMonotonic(const acquisition::CameraIntrinsics& camera) { return MonotonicFraction(camera) >= 1; }

namespace {

// The steps of Calibrate(), in the order it runs them. Each takes what the
// earlier ones made and appends to the summary's degradations in that order.

// What checking the input views found: the image size and, per capture
// position, the input view that targets it (-1: none).
struct CheckedViews {
  int width = 0, height = 0;
  std::vector<int> view_of_position;
};

// Step 1: the views must agree with each other and the capture (sizes, ids,
// finite pixels inside the image, one target view per position). Throws
// nfp::Error naming the view and the field.
CheckedViews CheckViews(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                        const acquisition::CalibrationBoard& board, CalibrateSummary& summary) {
  if (views.empty()) throw Error({.field = "views", .rule = "no views to calibrate from"});
  CheckedViews out;
  const int width = out.width = views[0].width_px, height = out.height = views[0].height_px;
  if (capture && (width != capture->nominal_camera.width_px || height != capture->nominal_camera.height_px)) {
    ViewError(views[0], 0, "width_px x height_px", std::to_string(width) + "x" + std::to_string(height),
              "must equal the capture's camera, " + std::to_string(capture->nominal_camera.width_px) + "x" +
                  std::to_string(capture->nominal_camera.height_px));
  }
  const auto& corners = board.corners_in_board();
  std::vector<int>& seen_position = out.view_of_position;
  seen_position.assign(capture ? capture->positions.size() : 0, -1);
  bool position_without_capture = false;
  for (size_t i = 0; i < views.size(); ++i) {
    const ViewObservations& v = views[i];
    if (v.width_px != width || v.height_px != height) {
      ViewError(v, i, "width_px x height_px", std::to_string(v.width_px) + "x" + std::to_string(v.height_px),
                "all views must have the size of the first, " + std::to_string(width) + "x" + std::to_string(height));
    }
    if (!(width > 0 && height > 0)) ViewError(v, i, "width_px", std::to_string(width), "must be > 0");
    if (v.ids.size() != v.pixels.size()) {
      ViewError(v, i, "ids", std::to_string(v.ids.size()), "must have one id per pixel (" + std::to_string(v.pixels.size()) + ")");
    }
    for (size_t k = 0; k < v.ids.size(); ++k) {
      if (v.ids[k] < 0 || v.ids[k] >= static_cast<int>(corners.size()) || (k > 0 && v.ids[k] <= v.ids[k - 1])) {
        ViewError(v, i, "ids[" + std::to_string(k) + "]", std::to_string(v.ids[k]),
                  "ids must ascend without duplicates, within the board's " + std::to_string(corners.size()) + " corners");
      }
      const Eigen::Vector2d& p = v.pixels[k];
      if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
        ViewError(v, i, "pixels[" + std::to_string(k) + "]", Fixed(p.x(), 3) + ", " + Fixed(p.y(), 3),
                  "corner pixels must be finite (NaN or Inf from detection)");
      }
      if (p.x() < -1 || p.y() < -1 || p.x() > width || p.y() > height) {
        ViewError(v, i, "pixels[" + std::to_string(k) + "]", Fixed(p.x(), 3) + ", " + Fixed(p.y(), 3),
                  "corner pixels must lie in the image");
      }
    }
    if (v.kind == ViewKind::kPosition && capture) {
      if (v.position < 0 || v.position >= static_cast<int>(capture->positions.size())) {
        ViewError(v, i, "position", std::to_string(v.position),
                  "must index the capture's " + std::to_string(capture->positions.size()) + " positions");
      }
      if (seen_position[static_cast<size_t>(v.position)] >= 0) {
        ViewError(v, i, "position", std::to_string(v.position), "two target views for one position");
      }
      seen_position[static_cast<size_t>(v.position)] = static_cast<int>(i);
    }
    if (v.kind == ViewKind::kPosition && !capture) position_without_capture = true;
  }
  if (position_without_capture) {
    summary.degradations.push_back("position views without a capture manifest are used as intrinsics views");
  }
  return out;
}

// Step 2: the views detection made usable and with enough corners, their
// corners in the pose's source frame (luminaire for positions, board for
// intrinsics views). summary.views gets one outcome per input view.
std::vector<ViewData> UsableViews(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                                  const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                                  CalibrateSummary& summary) {
  const auto& corners = board.corners_in_board();
  const Pose luminaire_from_board = capture ? capture->luminaire_from_board : Pose{};
  std::vector<ViewData> data;
  summary.views.resize(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    const ViewObservations& v = views[i];
    ViewOutcome& o = summary.views[i];
    o.image = v.image;
    o.kind = v.kind;
    o.position = v.position;
    o.corners = static_cast<int>(v.ids.size());
    if (!v.usable) {
      o.reason = v.reason.empty() ? "unusable (detection gave no reason)" : v.reason;
      continue;
    }
    if (o.corners < options.min_corners_per_view) {
      o.reason = std::to_string(o.corners) + " corners < " + std::to_string(options.min_corners_per_view);
      continue;
    }
    ViewData d;
    d.input = static_cast<int>(i);
    d.position = v.kind == ViewKind::kPosition && capture;
    if (d.position) {
      d.slot = v.position;
      d.nominal = capture->positions[static_cast<size_t>(v.position)].nominal_angles;
    }
    for (size_t k = 0; k < v.ids.size(); ++k) {
      const Eigen::Vector3d& b = corners[static_cast<size_t>(v.ids[k])];
      d.board_points.push_back(b);
      d.points.push_back(d.position ? luminaire_from_board * b : b);
      d.pixels.push_back(v.pixels[k]);
    }
    data.push_back(std::move(d));
  }
  return data;
}

// No view is left: the error lists why each was dropped.
[[noreturn]] void ThrowNoUsableView(size_t input_views, const CalibrateSummary& summary) {
  std::string reasons;
  for (const ViewOutcome& o : summary.views) {
    if (!o.used && !o.reason.empty() && reasons.size() < 300) reasons += (reasons.empty() ? "" : "; ") + o.image + ": " + o.reason;
  }
  throw Error({.field = "views", .value = std::to_string(input_views) + " views",
               .rule = "none is usable (" + reasons + ")"});
}

// The starting camera and each view's camera_from_board.
struct InitialCamera {
  cv::Mat camera_matrix, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  bool guess = false;  // started from a guess (the nominal camera or, for one view, the image centre)
};

// The views cv::calibrateCamera starts from: all of them up to
// kMaxStartViews, else that many evenly spread, the intrinsics views (varied
// tilts, made for it) up to half of them first. calibrateCamera's
// Levenberg-Marquardt solves dense normal equations over every view's pose,
// cubic in the views (issue 16: 75 % of calibrating 160 positions); a start
// needs only enough views to fix the camera, and the bundle adjustment then
// refines every view. 100 keeps the default rig's 92 views whole.
constexpr size_t kMaxStartViews = 100;

std::vector<size_t> StartSample(const std::vector<ViewData>& data) {
  std::vector<size_t> all(data.size());
  for (size_t j = 0; j < data.size(); ++j) all[j] = j;
  if (data.size() <= kMaxStartViews) return all;
  std::vector<size_t> intrinsics, positions;
  for (size_t j = 0; j < data.size(); ++j) (data[j].position ? positions : intrinsics).push_back(j);
  auto spread = [](const std::vector<size_t>& from, size_t count, std::vector<size_t>& to) {
    count = std::min(count, from.size());
    for (size_t i = 0; i < count; ++i) to.push_back(from[i * from.size() / count]);
  };
  std::vector<size_t> out;
  spread(intrinsics, kMaxStartViews / 2, out);
  spread(positions, kMaxStartViews - out.size(), out);
  if (out.size() < kMaxStartViews) {  // few positions: more intrinsics views
    out.clear();
    spread(positions, kMaxStartViews / 2, out);
    spread(intrinsics, kMaxStartViews - out.size(), out);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Step 3: cv::calibrateCamera (k1 k2 p1 p2) on StartSample's views, from the
// nominal camera when there is a capture; if it fails (or is not asked for)
// with a capture, the nominal camera and solvePnP per view. Throws without a
// capture if the views do not constrain the camera.
InitialCamera StartCamera(const std::vector<ViewData>& data, const CaptureManifest* capture,
                          const CalibrateOptions& options, int width, int height, CalibrateSummary& summary) {
  InitialCamera out;
  const bool single = data.size() == 1;
  cv::Mat& k_cv = out.camera_matrix;
  cv::Mat& d_cv = out.distortion;
  k_cv = cv::Mat::eye(3, 3, CV_64F);
  d_cv = cv::Mat::zeros(1, 5, CV_64F);
  bool& guess = out.guess;
  if (capture) {
    const CameraIntrinsics& n = capture->nominal_camera;
    k_cv.at<double>(0, 0) = n.fx;
    k_cv.at<double>(1, 1) = n.fy;
    k_cv.at<double>(0, 2) = n.cx;
    k_cv.at<double>(1, 2) = n.cy;
    for (int i = 0; i < 4; ++i) d_cv.at<double>(0, i) = n.distortion[static_cast<size_t>(i)];
    guess = true;
  } else if (single) {
    // One view cannot start Zhang's method with a free principal point: a
    // 53 degree field of view and the image centre.
    k_cv.at<double>(0, 0) = k_cv.at<double>(1, 1) = std::max(width, height);
    k_cv.at<double>(0, 2) = (width - 1) / 2.0;
    k_cv.at<double>(1, 2) = (height - 1) / 2.0;
    guess = true;
  }
  std::vector<std::vector<cv::Point3f>> object(data.size());
  std::vector<std::vector<cv::Point2f>> image(data.size());
  for (size_t j = 0; j < data.size(); ++j) {
    for (size_t k = 0; k < data[j].pixels.size(); ++k) {
      const Eigen::Vector3d& b = data[j].board_points[k];
      object[j].emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(b.z()));
      image[j].emplace_back(static_cast<float>(data[j].pixels[k].x()), static_cast<float>(data[j].pixels[k].y()));
    }
  }
  std::vector<cv::Mat>& rvecs = out.rvecs;
  std::vector<cv::Mat>& tvecs = out.tvecs;
  std::string start_failure;
  bool started = false;
  if (options.use_calibrate_camera || !capture) {
    const int flags = cv::CALIB_FIX_K3 | (guess ? cv::CALIB_USE_INTRINSIC_GUESS : 0) |
                      (single ? cv::CALIB_FIX_PRINCIPAL_POINT : 0);
    const std::vector<size_t> sample = StartSample(data);
    std::vector<std::vector<cv::Point3f>> sample_object;
    std::vector<std::vector<cv::Point2f>> sample_image;
    for (size_t j : sample) {
      sample_object.push_back(object[j]);
      sample_image.push_back(image[j]);
    }
    try {
      std::vector<cv::Mat> sample_rvecs, sample_tvecs;
      const double rms =
          cv::calibrateCamera(sample_object, sample_image, cv::Size(width, height), k_cv, d_cv, sample_rvecs,
                              sample_tvecs, flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
      started = std::isfinite(rms) && cv::checkRange(k_cv) && cv::checkRange(d_cv) && k_cv.at<double>(0, 0) > 0 &&
                k_cv.at<double>(1, 1) > 0;
      if (started) {
        // The views left out of the sample get their pose from the camera
        // calibrateCamera found, one PnP each (linear in the views).
        rvecs.assign(data.size(), cv::Mat());
        tvecs.assign(data.size(), cv::Mat());
        for (size_t i = 0; i < sample.size(); ++i) {
          rvecs[sample[i]] = sample_rvecs[i];
          tvecs[sample[i]] = sample_tvecs[i];
        }
        for (size_t j = 0; j < data.size(); ++j) {
          if (!rvecs[j].empty()) continue;
          cv::solvePnP(object[j], image[j], k_cv, d_cv, rvecs[j], tvecs[j], false, cv::SOLVEPNP_IPPE);
          cv::solvePnPRefineLM(object[j], image[j], k_cv, d_cv, rvecs[j], tvecs[j]);
        }
      }
      for (size_t j = 0; started && j < rvecs.size(); ++j) started = cv::checkRange(rvecs[j]) && cv::checkRange(tvecs[j]);
      if (!started) start_failure = "cv::calibrateCamera gave a non-finite or negative camera";
    } catch (const cv::Exception& e) {
      start_failure = std::string("cv::calibrateCamera failed: ") + e.err;
    }
  } else {
    start_failure = "calibrateCamera not requested";
  }
  if (!started) {
    if (!capture) {
      throw Error({.field = "views", .value = std::to_string(data.size()) + " usable views",
                   .rule = start_failure + " (the views do not constrain the camera: add views at varied tilts)"});
    }
    const CameraIntrinsics& n = capture->nominal_camera;
    k_cv = (cv::Mat_<double>(3, 3) << n.fx, 0, n.cx, 0, n.fy, n.cy, 0, 0, 1);
    d_cv = cv::Mat::zeros(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) d_cv.at<double>(0, i) = n.distortion[static_cast<size_t>(i)];
    rvecs.assign(data.size(), cv::Mat());
    tvecs.assign(data.size(), cv::Mat());
    for (size_t j = 0; j < data.size(); ++j) {
      cv::Mat rv, tv;
      cv::solvePnP(object[j], image[j], k_cv, d_cv, rv, tv, false, cv::SOLVEPNP_IPPE);
      rvecs[j] = rv;
      tvecs[j] = tv;
    }
    if (options.use_calibrate_camera) {
      summary.degradations.push_back(start_failure + "; started from the nominal camera and solvePnP");
    }
  }
  return out;
}

// Step 4: the starting parameters for the solver. Views whose board is
// tilted past max_view_tilt_deg are dropped from `data` (their outcome says
// so); a position's pose is camera_from_luminaire, an intrinsics view's
// camera_from_board. With one view left the principal point is held, at the
// image centre unless the nominal camera started it. Sets `fix_pp`.
Params StartParams(const InitialCamera& start, const CaptureManifest* capture, const CalibrateOptions& options,
                   int width, int height, std::vector<ViewData>& data, bool& fix_pp, CalibrateSummary& summary) {
  Params init;
  const cv::Mat& k_cv = start.camera_matrix;
  const cv::Mat& d_cv = start.distortion;
  init.intrinsics = {k_cv.at<double>(0, 0), k_cv.at<double>(1, 1), k_cv.at<double>(0, 2), k_cv.at<double>(1, 2)};
  for (int i = 0; i < 5; ++i) init.distortion[static_cast<size_t>(i)] = d_cv.at<double>(0, i);
  init.distortion[4] = 0;  // k3 was held; the ladder frees it
  const Pose luminaire_from_board = capture ? capture->luminaire_from_board : Pose{};
  const Pose board_from_luminaire = luminaire_from_board.Inverse();
  std::vector<ViewData> kept;
  for (size_t j = 0; j < data.size(); ++j) {
    cv::Mat rv, tv;
    start.rvecs[j].convertTo(rv, CV_64F);
    start.tvecs[j].convertTo(tv, CV_64F);
    const Pose camera_from_board = Pose::FromRvecTvec({rv.at<double>(0), rv.at<double>(1), rv.at<double>(2)},
                                                      {tv.at<double>(0), tv.at<double>(1), tv.at<double>(2)});
    ViewOutcome& o = summary.views[static_cast<size_t>(data[j].input)];
    o.tilt_deg = std::acos(std::min(1.0, std::abs(camera_from_board.rotation(2, 2)))) * kRadToDeg;
    if (!(o.tilt_deg <= options.max_view_tilt_deg)) {
      o.reason = "grazing: board tilt " + Fixed(o.tilt_deg, 1) + " deg > " + Fixed(options.max_view_tilt_deg, 1);
      continue;
    }
    init.pose.push_back(PoseArray(data[j].position ? camera_from_board * board_from_luminaire : camera_from_board));
    kept.push_back(std::move(data[j]));
  }
  data = std::move(kept);
  fix_pp = data.size() == 1;
  if (fix_pp) {
    summary.degradations.push_back("a single view: principal point held at (" + Fixed(init.intrinsics[2], 2) + ", " +
                                   Fixed(init.intrinsics[3], 2) + ") px, the " +
                                   (capture ? "nominal camera's" : "image centre") +
                                   "; the ladder is scored on training RMS");
    if (!capture || !start.guess) {
      init.intrinsics[2] = (width - 1) / 2.0;
      init.intrinsics[3] = (height - 1) / 2.0;
    }
  }
  return init;
}

// What the lens ladder chose.
struct LensChoice {
  Rung accepted;
  std::string choice;  // why, in words (Calibration::choice starts with it)
};

// Step 5: the lens ladder under free poses. Each rung starts from the last
// accepted one and is accepted if it lowers the held-out RMS by more than
// ladder_margin, its new coefficients are significant and its distortion
// does not fold inside the observed corners; ladder_patience rejections in a
// row stop the climb. Every rung's score goes to `ladder`.
LensChoice ClimbLensLadder(Context& ctx, const Params& init, bool fix_pp, int width, int height,
                           std::vector<ModelScore>& ladder, CalibrateSummary& summary) {
  const CalibrateOptions& options = ctx.options;
  const std::vector<ViewData>& data = ctx.views;
  std::vector<LensModel> rungs;
  if (options.lens) {
    rungs.push_back(*options.lens);
  } else {
    for (int i = 0; i < kLensModelCount; ++i) rungs.push_back(static_cast<LensModel>(i));
  }
  std::optional<Rung> accepted;
  std::string accepted_fold_note;
  int rejections = 0;
  for (LensModel lens : rungs) {
    Rung r;
    r.model = {lens, RigModel::kFreePoses, fix_pp};
    r.params = accepted ? accepted->params : init;
    const std::vector<int> free = FreeDistortionCoefficients(lens);
    for (int i = 0; i < kDistortionSize; ++i) {
      if (std::find(free.begin(), free.end(), i) == free.end()) r.params.distortion[static_cast<size_t>(i)] = 0;
    }
    FitRung(ctx, r);
    const CameraIntrinsics rung_camera = CameraOf(r.params, width, height);
    const std::vector<double> reach = MonotonicReach(rung_camera), observed = ObservedReach(data, rung_camera);
    const double min_reach = *std::min_element(reach.begin(), reach.end());
    double inside = 1;  // the worst fold inside the observed corners (fraction of the way to the border)
    double observed_there = 0;
    for (size_t b = 0; b < reach.size(); ++b) {
      if (observed[b] > reach[b] && reach[b] < inside) {
        inside = reach[b];
        observed_there = observed[b];
      }
    }
    r.score.monotonic = min_reach >= 1;
    std::string fold_note;
    std::vector<std::string> faults;
    if (!r.stats.converged) faults.push_back("solver: " + r.stats.termination);
    if (inside < 1) {
      faults.push_back("distortion folds over " + Fixed(100 * inside, 0) +
                       " % of the way to the image border, inside the observed corners (" + Fixed(100 * observed_there, 0) + " %)");
    } else if (min_reach < 1) {
      fold_note = "distortion monotonic only " + Fixed(100 * min_reach, 0) +
                  " % of the way to the image border, beyond every observed corner: pixels farther out are outside the "
                  "model's valid field";
    }
    if (options.compute_covariance && !r.covariance.ok) faults.push_back("covariance rank-deficient");
    if (!accepted) {
      r.score.max_significance = MinSignificance(r, free);
      r.score.accepted = true;
      r.score.verdict = options.lens ? "fixed by the caller" : "the first rung";
      if (!faults.empty()) {
        std::string f;
        for (const std::string& x : faults) f += "; " + x;
        r.score.verdict += f;
        summary.degradations.push_back("lens " + LensModelName(lens) + f);
      }
      if (!fold_note.empty()) r.score.verdict += "; " + fold_note;
      ladder.push_back(r.score);
      accepted = std::move(r);
      accepted_fold_note = fold_note;
      continue;
    }
    std::vector<int> added;
    const std::vector<int> before = FreeDistortionCoefficients(accepted->model.lens);
    for (int i : free) {
      if (std::find(before.begin(), before.end(), i) == before.end()) added.push_back(i);
    }
    r.score.max_significance = MinSignificance(r, added);
    const double now = Score(r.score), was = Score(accepted->score);
    const bool wins = now < was * (1 - options.ladder_margin);
    if (!wins) faults.push_back("held-out RMS " + Fixed(was, 4) + " -> " + Fixed(now, 4) + " px (" + Percent(now, was) +
                                ", needs < -" + Fixed(100 * options.ladder_margin, 1) + " %)");
    if (options.compute_covariance && r.covariance.ok && !(r.score.max_significance > options.min_significance)) {
      std::string worst;
      double w = std::numeric_limits<double>::infinity();
      for (int i : added) {
        const double s = MinSignificance(r, {i});
        if (s < w) {
          w = s;
          worst = DistortionName(i);
        }
      }
      faults.push_back(worst + " not significant (" + Fixed(w, 2) + " sigma <= " + Fixed(options.min_significance, 1) + ")");
    }
    if (faults.empty()) {
      r.score.accepted = true;
      r.score.verdict = "accepted: held-out RMS " + Fixed(was, 4) + " -> " + Fixed(now, 4) + " px (" + Percent(now, was) +
                        "), new coefficients >= " + Fixed(r.score.max_significance, 1) + " sigma";
      if (!fold_note.empty()) r.score.verdict += "; " + fold_note;
      ladder.push_back(r.score);
      accepted = std::move(r);
      accepted_fold_note = fold_note;
      rejections = 0;
      continue;
    }
    r.score.verdict = "rejected: ";
    for (size_t i = 0; i < faults.size(); ++i) r.score.verdict += (i ? "; " : "") + faults[i];
    ladder.push_back(r.score);
    if (++rejections >= options.ladder_patience) break;
  }
  LensChoice out;
  out.choice = "lens " + LensModelName(accepted->model.lens) +
               (options.lens ? " (fixed by the caller)"
                             : ": the last rung that lowered the held-out RMS by more than " +
                                   Fixed(100 * options.ladder_margin, 1) + " % with every new coefficient above " +
                                   Fixed(options.min_significance, 1) + " sigma and the distortion monotonic");
  if (!accepted_fold_note.empty()) summary.degradations.push_back("lens " + LensModelName(accepted->model.lens) + ": " + accepted_fold_note);
  out.accepted = std::move(*accepted);
  return out;
}

// What the rig choice made.
struct RigChoice {
  Rung chosen;
  // Under free poses: the gantry fitted to the same views, to predict the
  // poses of positions whose own view was dropped.
  std::optional<std::array<double, kGantrySize>> gantry_predictor;
};

// Step 6: free poses against the parametric gantry, with the chosen lens.
// The gantry is kept if its held-out RMS is within rig_margin of free poses'
// (or the caller fixed it); under free poses a converged gantry fit is kept
// as the predictor of positions without a usable view. Appends the choice to
// `choice` and the gantry's score to `ladder`.
RigChoice ChooseRig(Context& ctx, Rung lens_choice, bool fix_pp, bool some_position_unseen, int width, int height,
                    std::string& choice, std::vector<ModelScore>& ladder, CalibrateSummary& summary) {
  const CalibrateOptions& options = ctx.options;
  RigChoice out;
  Rung& chosen = out.chosen;
  chosen = std::move(lens_choice);
  bool any_position = false;
  for (const ViewData& d : ctx.views) any_position = any_position || d.position;
  if (!any_position) return out;
  auto fit_gantry = [&] {
    Rung g;
    g.model = {chosen.model.lens, RigModel::kParametricGantry, fix_pp};
    g.params = chosen.params;
    g.params.gantry.fill(0);
    FitRung(ctx, g);
    g.score.monotonic = MonotonicFraction(CameraOf(g.params, width, height)) >= 1;
    return g;
  };
  const std::string obstacle = ParametricGantryObstacle(ctx);
  const bool forced = options.rig.has_value();
  if (forced && *options.rig == RigModel::kParametricGantry && !obstacle.empty()) {
    throw Error({.field = "rig", .value = "parametric_gantry", .rule = "cannot be identified here: " + obstacle});
  }
  if (!obstacle.empty()) {
    choice += "; rig free_poses (parametric gantry not tried: " + obstacle + ")";
  } else if (forced && *options.rig == RigModel::kFreePoses) {
    choice += "; rig free_poses (fixed by the caller)";
    if (options.predict_unseen_poses && some_position_unseen) {
      const Rung g = fit_gantry();
      if (g.stats.converged) out.gantry_predictor = g.params.gantry;
    }
  } else {
    Rung g = fit_gantry();
    const double now = Score(g.score), was = Score(chosen.score);
    const bool ok = g.stats.converged && (!options.compute_covariance || g.covariance.ok);
    if (forced) {
      g.score.accepted = true;
      g.score.verdict = "fixed by the caller";
      if (!ok) summary.degradations.push_back("parametric gantry: " + g.stats.termination + (g.covariance.ok ? "" : ", covariance rank-deficient"));
      choice += "; rig parametric_gantry (fixed by the caller)";
      ladder.push_back(g.score);
      chosen = std::move(g);
    } else if (ok && now <= was * (1 + options.rig_margin)) {
      g.score.accepted = true;
      g.score.verdict = "accepted: held-out RMS " + Fixed(now, 4) + " px within " + Fixed(100 * options.rig_margin, 0) +
                        " % of free poses' " + Fixed(was, 4) + " px (" + Percent(now, was) + ")";
      choice += "; rig parametric_gantry: it predicts held-out positions within " + Fixed(100 * options.rig_margin, 0) +
                " % of the RMS free poses reach by refitting them, with " + std::to_string(kGantryFree) +
                " parameters instead of 6 per position";
      ladder.push_back(g.score);
      chosen = std::move(g);
    } else {
      g.score.verdict = "rejected: " + (ok ? "held-out RMS " + Fixed(now, 4) + " px vs free poses' " + Fixed(was, 4) +
                                                 " px (" + Percent(now, was) + ", allowed +" +
                                                 Fixed(100 * options.rig_margin, 0) + " %)"
                                           : std::string("solver or covariance failed"));
      choice += "; rig free_poses: the parametric gantry " + g.score.verdict.substr(10) +
                " (the rig moves in ways the gantry model does not hold, e.g. per-position jitter)";
      ladder.push_back(g.score);
      if (options.predict_unseen_poses && some_position_unseen && g.stats.converged) out.gantry_predictor = g.params.gantry;
    }
  }
  return out;
}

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
          "covariance rank-deficient: some parameters are not observable from these views (all fronto-parallel, or too "
          "few); add views tilted 20-45 degrees");
    } else {
      const double sfx = std::sqrt(chosen.covariance.global(0, 0)) / p.intrinsics[0];
      const double scx = std::sqrt(chosen.covariance.global(2, 2)), scy = std::sqrt(chosen.covariance.global(3, 3));
      if (!(sfx <= options.max_focal_sigma_rel)) {
        usable = false;
        summary.degradations.push_back("focal length unobservable: sigma(fx)/fx = " + Fixed(100 * sfx, 3) + " % > " +
                                       Fixed(100 * options.max_focal_sigma_rel, 3) +
                                       " % (views nearly fronto-parallel? add tilted views)");
      }
      if (!(std::max(scx, scy) <= options.max_principal_sigma_px)) {
        usable = false;
        summary.degradations.push_back("principal point unobservable: sigma (" + Fixed(scx, 2) + ", " + Fixed(scy, 2) +
                                       ") px > " + Fixed(options.max_principal_sigma_px, 2) + " px");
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
  if (!chosen.stats.converged) summary.degradations.push_back("final solve did not converge: " + chosen.stats.termination);
  return usable;
}

}  // namespace

Calibration Calibrate(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                      const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                      CalibrateSummary* summary_out) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Validate();
  CalibrateSummary summary;
  const CheckedViews checked = CheckViews(views, capture, board, summary);
  const int width = checked.width, height = checked.height;

  std::vector<ViewData> data = UsableViews(views, capture, board, options, summary);
  if (data.empty()) ThrowNoUsableView(views.size(), summary);
  const InitialCamera start = StartCamera(data, capture, options, width, height, summary);
  bool fix_pp = false;
  const Params init = StartParams(start, capture, options, width, height, data, fix_pp, summary);
  if (data.empty()) ThrowNoUsableView(views.size(), summary);

  const int threads =
      options.threads > 0 ? options.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  Context ctx{data, capture, options, threads};
  Calibration c;
  LensChoice lens = ClimbLensLadder(ctx, init, fix_pp, width, height, c.ladder, summary);
  std::string choice = std::move(lens.choice);

  // Which used view (index into data) each input view became; -1: dropped.
  std::vector<int> view_of_input(views.size(), -1);
  for (size_t j = 0; j < data.size(); ++j) view_of_input[static_cast<size_t>(data[j].input)] = static_cast<int>(j);
  const bool some_position_unseen =
      std::any_of(checked.view_of_position.begin(), checked.view_of_position.end(), [&](int input) {
        return input < 0 || view_of_input[static_cast<size_t>(input)] < 0;
      });
  const RigChoice rig =
      ChooseRig(ctx, std::move(lens.accepted), fix_pp, some_position_unseen, width, height, choice, c.ladder, summary);
  const Rung& chosen = rig.chosen;

  FillModel(chosen, capture, width, height, c);
  c.choice = choice;
  summary.termination = chosen.stats.termination;
  FillViewOutcomes(ctx, chosen, view_of_input, summary);
  const bool have_cov = options.compute_covariance && chosen.covariance.ok;
  const std::vector<int> index = FillGlobalCovariance(chosen, have_cov, c);
  if (capture) {
    const std::vector<std::string> unseen_reason = FillPositions(data, *capture, chosen, checked, view_of_input, index,
                                                                 have_cov, rig.gantry_predictor, summary, c);
    if (rig.gantry_predictor) {
      TrustPredictedPoses(*capture, *rig.gantry_predictor, unseen_reason, options, have_cov, choice, c);
      c.choice = choice;
    }
  }
  const bool usable = AssessUncertainty(ctx, chosen, capture, width, height, c, summary);

  summary.usable = usable;
  summary.solves = ctx.solves;
  std::ostringstream msg;
  msg << (usable ? "usable" : "NOT usable") << ": " << summary.termination << ", " << summary.views_used
      << " views used, " << summary.views_dropped << " dropped, residual RMS " << Fixed(c.residual_rms_px, 4) << " px";
  for (const std::string& d : summary.degradations) msg << "; " << d;
  summary.message = msg.str();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (summary_out) *summary_out = std::move(summary);
  return c;
}

}  // namespace nfp::calibration
