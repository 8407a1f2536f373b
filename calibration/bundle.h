// The bundle-adjustment problem of Calibrate() in Ceres: the views' corner
// residuals (solve_model.h) with a Huber loss over the intrinsics, the
// distortion coefficients the lens model frees, and the free poses or the
// parametric gantry; its solve and its covariance. Internal to the
// calibration library.
#pragma once

#include <ceres/ceres.h>

#include <map>
#include <vector>

#include "calibrate_internal.h"

namespace nfp::calibration::internal {

// The bundle-adjustment problem over `subset` of the views. Parameter blocks
// point into `params`, which must outlive it.
class Bundle {
 public:
  // global_fixed: only the views' poses are free (held-out refits).
  Bundle(Context& ctx, const Model& m, Params& params, const std::vector<int>& subset, bool global_fixed);

  Stats Solve();
  Stats Evaluate() const;
  double ViewSsr(int v) const { return ViewSquaredResiduals(ctx_, model_, params_, v); }


  // The covariance (see calibration.h), scaled by sigma2. Ceres computes the
  // global blocks (its QR factors the whole Jacobian, so a rank deficiency
  // anywhere still fails); each position's pose blocks then follow from the
  // block inverse of the normal equations H = [V W; W^T U], V block diagonal
  // over the poses: cov(p_i, g) = -V_i^-1 W_i cov(g, g) and cov(p_i, p_i) =
  // V_i^-1 + V_i^-1 W_i cov(g, g) W_i^T V_i^-1. Asking Ceres for the pose
  // blocks too costs one back-substitution per pose column: quadratic in the
  // positions (issue 16).
  Covariance ComputeCovariance(double sigma2);

 private:
  // ComputeCovariance's pose blocks from the unscaled global ones in `c`
  // (see there). False if a pose's own normal matrix is singular.
  bool PoseCovariances(Covariance& c) const;


  Context& ctx_;
  Model model_;
  Params& params_;
  std::vector<int> subset_;
  bool global_fixed_ = false;
  ceres::Problem problem_;
  std::map<int, std::vector<ceres::ResidualBlockId>> residuals_;  // per view with a pose
  bool has_gantry_ = false;
};

}  // namespace nfp::calibration::internal
