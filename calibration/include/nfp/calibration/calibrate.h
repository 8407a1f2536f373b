// Calibrating a camera and a gantry from board observations: OpenCV's
// calibrateCamera to start, then bundle adjustment in Ceres with a robust
// loss over intrinsics, distortion and the poses (free per position, or a
// parametric gantry), model selection on held-out views, and the covariance
// scaled by the residual variance (see calibration.h for what it is over).
//
// The problem. Every used view contributes one residual pair per corner:
// the corner's predicted pixel minus the detected one (pixels, OpenCV's
// convention: integer coordinates at pixel centres). An intrinsics view has
// its own camera_from_board pose (a nuisance parameter); a gantry position
// has either a free camera_from_luminaire pose, with the board's pose in the
// luminaire frame known from the manifest (camera_from_board =
// camera_from_luminaire * luminaire_from_board), or the pose the parametric
// gantry gives at its nominal angles. The board fixes the luminaire frame,
// so no pose has gauge freedom. All derivatives are Ceres's automatic ones
// (no hand-written Jacobian).
//
// Model selection (the "ladder"). Lens models are tried simplest first,
// each warm-started from the last accepted one, with free poses. A rung is
// accepted only if (1) its held-out RMS (k-fold over views: fit on the other
// folds, then refit only the held-out views' own poses and score them) is
// below the accepted model's by more than `ladder_margin_noise_multiple`
// times what noise-only coefficients would change it by, (2) every
// coefficient it adds has |value| / sigma above `min_significance`, and (3)
// the distortion stays radially monotonic out to the image corners
// (MonotonicFraction below: beyond the observed corners only a stated degradation). Then the
// parametric gantry is tried with the chosen lens: its held-out positions are
// predicted from the gantry alone (nothing is refit), and it is chosen when
// that is within `rig_margin` of the free poses' score, because it explains
// every position with 7 numbers instead of 6 per position (model only what
// the rig requires). The parametric gantry holds elevation_offset_deg and
// arm_length_error_m at zero: a rotation about the elevation axis through
// the centre and a shift along the arm are fixed transforms in the arm
// frame, exactly absorbed by the mount offset and tilt (they would make the
// problem rank-deficient); the poses are unaffected.
//
// Degradations, stated in CalibrateSummary::message and never silent:
// a single view fixes the principal point at the image centre (or the
// nominal camera's) and scores the ladder on training RMS; views more
// edge-on than `max_view_tilt_deg` are dropped as grazing; a rank-deficient
// covariance, or a focal length / principal point sigma above the stated
// limits (e.g. all views fronto-parallel), makes the calibration unusable.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nfp/acquisition/board.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibration.h"
#include "nfp/calibration/detect.h"
#include "nfp/calibration/observations.h"

namespace nfp::calibration {

// Ceres's linear solvers for the normal equations (Solver::Options::linear_solver_type).
enum class LinearSolver { kDenseSchur, kSparseSchur, kIterativeSchur, kSparseNormalCholesky };
std::string LinearSolverName(LinearSolver s);  // "dense_schur", ...
LinearSolver ParseLinearSolver(const std::string& name);

struct CalibrateOptions {
  std::optional<LensModel> lens;  // nullopt: climb the ladder (automatic)
  std::optional<RigModel> rig;    // nullopt: choose (automatic); ignored without a capture
  // Views are split into this many folds for held-out scores (view i in fold
  // i mod k); 0: no held-out scoring (the ladder then needs a fixed lens and
  // rig). Fewer views than folds: one fold per view.
  int holdout_folds = 5;
  // Huber loss scale (pixels): ten times the 0.1 px noise of good corners, so
  // inliers stay in the quadratic part, where the covariance is exact, and a
  // misdetected corner costs linearly.
  double robust_loss_scale_px = 1.0;
  // A rung must lower the held-out RMS by more than this many times what
  // its new coefficients would raise it by if they fitted only noise:
  // (added coefficients) / (2 x residuals) relative, the residuals being the
  // corner coordinates fitted. So the bar falls as the views grow, as the
  // noise-fitting change does (issue 16): a fixed 0.2 % stopped the ladder
  // at k1k2 from 320 positions of the default rig, where p1 p2 (4.5 sigma)
  // lowered the held-out RMS by 0.1 %, and at k1 from 1280. Twenty keeps the
  // default rig's choice at 80 positions (about 8800 residuals: a bar of
  // 0.11 % for k2, which gains 0.5 %; 0.23 % for p1 p2, which gain 0.3 %;
  // k3 gains nothing), with significance (below) as the second guard.
  double ladder_margin_noise_multiple = 20.0;
  // New coefficients must have |value| / sigma above this. 2 is the usual 5 %
  // test per coefficient; the held-out margin must be passed as well, so a
  // coefficient that fits only noise rarely gets through both. A stricter 3
  // rejected the default lens's real p2 (2.6 sigma at 0.1 px noise), and the
  // missing decentering then biased the principal point by 1 px (7 sigma).
  double min_significance = 2.0;
  // Stop climbing after this many consecutive rejected rungs (each later rung
  // contains the rejected rung's coefficients).
  int ladder_patience = 1;
  // The parametric gantry is chosen when its held-out RMS is at most (1 +
  // rig_margin) times the free poses': 5 % more RMS means an unmodelled
  // per-position scatter of at most sqrt(1.05^2 - 1) = 0.32 of the noise.
  double rig_margin = 0.05;
  // With free poses, a position whose target view is dropped (the board lost
  // at grazing angles) has no pose of its own. true: predict it from a
  // parametric gantry fitted to the same views (as the gantry model would),
  // with the scatter of the free poses about that gantry as its covariance,
  // so that its images are still used. false: leave the position out.
  bool predict_unseen_poses = true;
  // ... unless the free poses scatter about that gantry by more than this
  // (RMS rotation): then the gantry does not describe the rig, a predicted
  // pose would smear its images over the light field, and those positions
  // are left out with the reason. 1 deg is 17 mm at 1 m, about one spatial
  // cell of the finest preset on the lamp's 0.6 m opening. The scatter holds
  // the free poses' own error too: 0.02 deg on the default rig, 0.28 deg on
  // the 320 x 240 end-to-end rigs, where the predictions still bring the
  // spheres' flux from -15 % to -0.9 %.
  double max_predicted_scatter_deg = 1.0;
  int min_corners_per_view = 8;      // fewer: the view is dropped (a pose has 6 unknowns)
  double max_view_tilt_deg = 80;     // board normal against the camera axis; steeper: dropped as grazing
  // Limits beyond which the calibration is unusable (degenerate views).
  double max_focal_sigma_rel = 0.01;      // sigma(fx) / fx
  double max_principal_sigma_px = 10.0;   // sigma(cx), sigma(cy)
  LinearSolver linear_solver = LinearSolver::kSparseSchur;
  int max_iterations = 200;
  bool compute_covariance = true;  // false: no covariance, significance or uncertainty (fast re-solves)
  bool use_calibrate_camera = true;  // start from cv::calibrateCamera (else the nominal camera and solvePnP)
  int threads = 0;                // 0: all cores
  void Validate() const;          // throws nfp::Error naming the field
};

// Why calibration left a view out, beside ViewOutcome::reason's words.
enum class DropCode : uint8_t {
  kNone,           // used
  kDetection,      // detection found it unusable (ViewObservations::faults)
  kTooFewCorners,  // fewer than CalibrateOptions::min_corners_per_view
  kGrazing,        // board tilt beyond CalibrateOptions::max_view_tilt_deg
};

// The code's stable name, as report.json writes it: "none", "detection",
// "too_few_corners", "grazing".
std::string DropCodeName(DropCode code);

// What happened to one input view.
struct ViewOutcome {
  std::string image;
  ViewKind kind = ViewKind::kIntrinsics;
  int position = -1;
  bool used = false;
  std::string reason;  // why dropped (detection's reason or the solver's)
  DropCode drop = DropCode::kNone;  // the same as a code
  int corners = 0;
  double rms_px = std::numeric_limits<double>::quiet_NaN();  // per coordinate, final model
  double tilt_deg = std::numeric_limits<double>::quiet_NaN();  // board normal against the camera axis
};

// A calibration that holds with a stated limit (Calibrate's summary), as a
// code beside the words: as Ceres' TerminationType sits beside its message.
enum class DegradationCode : uint8_t {
  kPositionViewsAsIntrinsics,  // position views without a capture manifest
  kNominalStart,               // cv::calibrateCamera failed: started from the nominal camera and solvePnP
  kSingleView,                 // one view: principal point held, ladder scored on training RMS
  kFirstLensFaults,            // the first (or the caller's) lens model has faults, kept anyway
  kDistortionFoldsBeyondCorners,  // the chosen lens is monotonic only inside the observed corners
  kGantryFaults,               // the caller's parametric gantry did not converge or has no covariance
  kCovarianceRankDeficient,    // some parameters are not observable: unusable
  kFocalUnobservable,          // sigma(fx)/fx beyond the limit: unusable
  kPrincipalPointUnobservable,  // sigma(cx, cy) beyond the limit: unusable
  kNotConverged,               // the final solve did not converge: unusable
};

struct Degradation {
  DegradationCode code;
  std::string text;  // in words, with the numbers
};

// The code's stable name, as report.json writes it: the enumerator's name
// in snake case without the k ("focal_unobservable", ...).
std::string DegradationCodeName(DegradationCode code);

// OpenCV's default lens model (k1, k2, p1, p2, k3: what cv::calibrateCamera
// fits without flags) against the model the ladder chose: the same views
// calibrated with that lens and the chosen rig model, no held-out folds.
// Empty `changes` when the chosen model is OpenCV's default. Otherwise the
// change in fx, cx, cy from the chosen model to the default, each in pixels
// and in the chosen calibration's standard errors.
struct OpenCvDefaultComparison {
  bool differs = false;
  acquisition::CameraIntrinsics opencv_default;  // the camera with OpenCV's default model
  double fx_change_px = 0, cx_change_px = 0, cy_change_px = 0;  // default minus chosen
  double fx_change_sigmas = 0, cx_change_sigmas = 0, cy_change_sigmas = 0;
  std::string text;  // one line for people, "" when not `differs`
};

struct CalibrateSummary {
  bool usable = false;            // false: see message; the Calibration must not be used
  std::string message;            // termination and any degradation, in words
  std::string termination;        // Ceres's termination of the final solve ("CONVERGENCE", ...)
  double seconds = 0;
  int views_used = 0;
  int views_dropped = 0;
  int solves = 0;                 // Ceres solves run (ladder, folds, final)
  std::vector<ViewOutcome> views; // one per input view, in input order
  std::vector<Degradation> degradations;  // each stated degradation, in message order
  // CalibrateCapture's automatic ladder against OpenCV's default lens model
  // (CompareWithOpenCvDefault), for the report; empty from Calibrate, with
  // a fixed lens, or when the calibration is not usable.
  OpenCvDefaultComparison opencv_default;
};

// Calibrates from `views` (detection's output). With `capture` (not null)
// the kPosition views give the gantry poses and the rig model is chosen;
// without, only intrinsics (a plain folder of photos). Residual statistics
// are per coordinate (x and y residuals pooled). Throws nfp::Error for
// invalid options, NaN or out-of-range observations, views whose sizes
// disagree, or no usable view.
Calibration Calibrate(const std::vector<ViewObservations>& views, const acquisition::CaptureManifest* capture,
                      const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                      CalibrateSummary* summary = nullptr);

// See OpenCvDefaultComparison above.
OpenCvDefaultComparison CompareWithOpenCvDefault(const Calibration& chosen, const std::vector<ViewObservations>& views,
                                                 const acquisition::CaptureManifest* capture,
                                                 const acquisition::CalibrationBoard& board, CalibrateOptions options);

// Detection then calibration of a whole capture directory's manifest; with
// the automatic ladder and a usable result, also summary->opencv_default.
using CalibrateProgress = std::function<void(const std::string& stage, int done, int total)>;
Calibration CalibrateCapture(const acquisition::CaptureManifest& capture, const DetectOptions& detect,
                             const CalibrateOptions& options, CalibrateSummary* summary = nullptr,
                             const CalibrateProgress& progress = {});

// How far the lens stays radially monotonic: along 64 directions from the
// principal point, |Distort(r u)| must increase with r (steps of 1/200 of
// the way) until it reaches the image border. Returns the smallest fraction
// of the way to the border reached (1: monotonic over the whole image).
// The ladder refuses a rung that folds inside the observed corners and
// accepts, with a stated degradation, one that folds only beyond them (a
// strong barrel lens whose image corners no ray reaches).
double MonotonicFraction(const acquisition::CameraIntrinsics& camera);
bool DistortionMonotonic(const acquisition::CameraIntrinsics& camera);  // MonotonicFraction == 1

}  // namespace nfp::calibration
