#include "bundle.h"

#include <algorithm>
#include <cmath>

#include "nfp/core/error.h"

namespace nfp::calibration::internal {
namespace {

// Ceres stopping tolerances: far below what the noise moves (the Monte Carlo
// test compares standard deviations of 1e-4 relative), so the solver's own
// error never shows.
constexpr double kFunctionTolerance = 1e-12;
constexpr double kParameterTolerance = 1e-12;
constexpr double kGradientTolerance = 1e-14;
// The parametric gantry's entries held at zero (see calibrate.h): elevation
// offset and arm length error are exactly absorbed by the camera mount.
const std::vector<int> kGantryHeld = {1, 2};

ceres::LinearSolverType CeresSolver(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseSchur: return ceres::DENSE_SCHUR;
    case LinearSolver::kSparseSchur: return ceres::SPARSE_SCHUR;
    case LinearSolver::kIterativeSchur: return ceres::ITERATIVE_SCHUR;
    case LinearSolver::kSparseNormalCholesky: return ceres::SPARSE_NORMAL_CHOLESKY;
  }
  return ceres::SPARSE_SCHUR;
}

}  // namespace

Bundle::Bundle(Context& ctx, const Model& m, Params& params, const std::vector<int>& subset, bool global_fixed)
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

Stats Bundle::Solve() {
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

Stats Bundle::Evaluate() const {
  Stats st;
  for (int v : subset_) {
    st.ssr += ViewSsr(v);
    st.corners += static_cast<int>(ctx_.views[static_cast<size_t>(v)].points.size());
  }
  st.free_parameters = FreeParameters(ctx_, model_, subset_);
  return st;
}

Covariance Bundle::ComputeCovariance(double sigma2) {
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

bool Bundle::PoseCovariances(Covariance& c) const {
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

}  // namespace nfp::calibration::internal
