// Calibrate(): its steps in order (calibrate_internal.h says which file holds
// each), the options' validation and the linear solvers' names.
#include "nfp/calibration/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>

#include "calibrate_internal.h"
#include "nfp/core/error.h"

namespace nfp::calibration {

using acquisition::CaptureManifest;

std::string LinearSolverName(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseSchur: return "dense_schur";
    case LinearSolver::kSparseSchur: return "sparse_schur";
    case LinearSolver::kIterativeSchur: return "iterative_schur";
    case LinearSolver::kSparseNormalCholesky: return "sparse_normal_cholesky";
  }
  return "?";
}

std::string DropCodeName(DropCode code) {
  switch (code) {
    case DropCode::kNone: return "none";
    case DropCode::kDetection: return "detection";
    case DropCode::kTooFewCorners: return "too_few_corners";
    case DropCode::kGrazing: return "grazing";
  }
  return "?";
}

std::string DegradationCodeName(DegradationCode code) {
  switch (code) {
    case DegradationCode::kPositionViewsAsIntrinsics: return "position_views_as_intrinsics";
    case DegradationCode::kNominalStart: return "nominal_start";
    case DegradationCode::kSingleView: return "single_view";
    case DegradationCode::kFirstLensFaults: return "first_lens_faults";
    case DegradationCode::kDistortionFoldsBeyondCorners: return "distortion_folds_beyond_corners";
    case DegradationCode::kGantryFaults: return "gantry_faults";
    case DegradationCode::kCovarianceRankDeficient: return "covariance_rank_deficient";
    case DegradationCode::kFocalUnobservable: return "focal_unobservable";
    case DegradationCode::kPrincipalPointUnobservable: return "principal_point_unobservable";
    case DegradationCode::kNotConverged: return "not_converged";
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
  if (!(ladder_margin_noise_multiple >= 0 && ladder_margin_noise_multiple < 1e6))
    fail("ladder_margin_noise_multiple", ladder_margin_noise_multiple, "must be in [0, 1e6)");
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

Calibration Calibrate(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                      const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                      CalibrateSummary* summary_out) {
  using namespace internal;  // the steps (calibrate_internal.h)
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
  for (const Degradation& d : summary.degradations) msg << "; " << d.text;
  summary.message = msg.str();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (summary_out) *summary_out = std::move(summary);
  return c;
}

}  // namespace nfp::calibration
