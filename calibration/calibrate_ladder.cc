// Steps 5-6 of Calibrate(): the lens ladder under free poses and the rig
// choice, each rung fitted on all views and scored on held-out folds; the
// distortion's monotonicity check (calibrate.h's MonotonicFraction).
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <string>

#include "bundle.h"
#include "calibrate_internal.h"
#include "nfp/core/error.h"

namespace nfp::calibration::internal {
namespace {

// A parametric gantry needs positions at two latitudes at least (on one ring
// the azimuth offset is a fixed transform in the arm frame, like the mount).
constexpr double kDistinctLatitudeDeg = 1.0;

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

// The relative held-out RMS decrease a rung adding `added` coefficients must
// beat (CalibrateOptions::ladder_margin_noise_multiple): that many times
// added / (2 x residuals), the residuals the corner coordinates of `views`.
double LadderMargin(const CalibrateOptions& options, int added, const std::vector<ViewData>& views) {
  int64_t residuals = 0;
  for (const ViewData& v : views) residuals += 2 * static_cast<int64_t>(v.pixels.size());
  return residuals > 0 ? options.ladder_margin_noise_multiple * added / (2.0 * static_cast<double>(residuals)) : 0.0;
}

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

// Step 5: the lens ladder under free poses. Each rung starts from the last
// accepted one and is accepted if it lowers the held-out RMS by more than
// LadderMargin, its new coefficients are significant and its distortion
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
        summary.degradations.push_back({DegradationCode::kFirstLensFaults, "lens " + LensModelName(lens) + f});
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
    const double margin = LadderMargin(options, static_cast<int>(added.size()), data);
    const bool wins = now < was * (1 - margin);
    if (!wins) faults.push_back("held-out RMS " + Fixed(was, 4) + " -> " + Fixed(now, 4) + " px (" + Percent(now, was) +
                                ", needs < -" + Fixed(100 * margin, 3) + " %)");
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
                                   Fixed(options.ladder_margin_noise_multiple, 0) +
                                   " times what noise-only coefficients would, with every new coefficient above " +
                                   Fixed(options.min_significance, 1) + " sigma and the distortion monotonic");
  if (!accepted_fold_note.empty()) {
    summary.degradations.push_back({DegradationCode::kDistortionFoldsBeyondCorners,
                                    "lens " + LensModelName(accepted->model.lens) + ": " + accepted_fold_note});
  }
  out.accepted = std::move(*accepted);
  return out;
}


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
      if (!ok) {
        summary.degradations.push_back({DegradationCode::kGantryFaults,
                                        "parametric gantry: " + g.stats.termination +
                                            (g.covariance.ok ? "" : ", covariance rank-deficient")});
      }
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

}  // namespace nfp::calibration::internal

namespace nfp::calibration {

double MonotonicFraction(const acquisition::CameraIntrinsics& camera) {
  const std::vector<double> reach = internal::MonotonicReach(camera);
  return *std::min_element(reach.begin(), reach.end());
}

bool DistortionMonotonic(const acquisition::CameraIntrinsics& camera) { return MonotonicFraction(camera) >= 1; }

}  // namespace nfp::calibration
