// What the files of Calibrate() share (internal to the calibration library):
// the prepared views, the parameter vector, the fitted rungs, and each step
// of Calibrate() in the order it runs them (calibrate.h describes the
// method). The steps live in calibrate_views.cc (1-4: check the views, start
// the camera), calibrate_ladder.cc (5-6: the lens ladder and the rig
// choice, scored on held-out folds), calibrate_result.cc (7-12: the
// Calibration and its uncertainty); bundle.h is the Ceres problem.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibrate.h"
#include "nfp/core/format.h"
#include "solve_model.h"

namespace nfp::calibration::internal {

using acquisition::CameraIntrinsics;
using acquisition::CaptureManifest;
using acquisition::Pose;

// Ambient global vector: intrinsics, the 12 coefficients, the gantry's 9.
constexpr int kGlobalAmbient = kIntrinsicsSize + kDistortionSize + kGantrySize;
constexpr int kDistortionOffset = kIntrinsicsSize;
constexpr int kGantryOffset = kIntrinsicsSize + kDistortionSize;
// The parametric gantry's free entries: elevation offset and arm length
// error are held at zero, exactly absorbed by the camera mount (calibrate.h).
constexpr int kGantryFree = kGantrySize - 2;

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

// One rung as fitted on all views.
struct Rung {
  Model model;
  Params params;
  Stats stats;
  Covariance covariance;
  ModelScore score;
};

bool UsesPose(const ViewData& v, const Model& m);
// The free parameter count of `m` over `subset` (pose blocks of the views that have one).
int FreeParameters(const Context& ctx, const Model& m, const std::vector<int>& subset);
// Sum of squared residuals (pixels^2) of view `v` under `p`.
double ViewSquaredResiduals(const Context& ctx, const Model& m, const Params& p, int v);
acquisition::CameraIntrinsics CameraOf(const Params& p, int width, int height);
Pose PoseOf(const std::array<double, kPoseSize>& p);
std::array<double, kPoseSize> PoseArray(const Pose& pose);
Pose GantryPose(const acquisition::GantryGeometry& geometry, const acquisition::GantryAngles& nominal,
                const std::array<double, kGantrySize>& g);

// The steps of Calibrate(), in the order it runs them. Each takes what the
// earlier ones made and appends to the summary's degradations in that order.

// What checking the input views found: the image size and, per capture
// position, the input view that targets it (-1: none).
struct CheckedViews {
  int width = 0, height = 0;
  std::vector<int> view_of_position;
};

// The starting camera and each view's camera_from_board.
struct InitialCamera {
  cv::Mat camera_matrix, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  bool guess = false;  // started from a guess (the nominal camera or, for one view, the image centre)
};

// What the lens ladder chose.
struct LensChoice {
  Rung accepted;
  std::string choice;  // why, in words (Calibration::choice starts with it)
};

// What the rig choice made.
struct RigChoice {
  Rung chosen;
  // Under free poses: the gantry fitted to the same views, to predict the
  // poses of positions whose own view was dropped.
  std::optional<std::array<double, kGantrySize>> gantry_predictor;
};

// Step 1: the views must agree with each other and the capture (sizes, ids,
// finite pixels inside the image, one target view per position). Throws
// nfp::Error naming the view and the field.
CheckedViews CheckViews(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                        const acquisition::CalibrationBoard& board, CalibrateSummary& summary);

// Step 2: the views detection made usable and with enough corners, their
// corners in the pose's source frame (luminaire for positions, board for
// intrinsics views). summary.views gets one outcome per input view.
std::vector<ViewData> UsableViews(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                                  const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                                  CalibrateSummary& summary);

// No view is left: the error lists why each was dropped.
[[noreturn]] void ThrowNoUsableView(size_t input_views, const CalibrateSummary& summary);

// Step 3: cv::calibrateCamera (k1 k2 p1 p2) on StartSample's views, from the
// nominal camera when there is a capture; if it fails (or is not asked for)
// with a capture, the nominal camera and solvePnP per view. Throws without a
// capture if the views do not constrain the camera.
InitialCamera StartCamera(const std::vector<ViewData>& data, const CaptureManifest* capture,
                          const CalibrateOptions& options, int width, int height, CalibrateSummary& summary);

// Step 4: the starting parameters for the solver. Views whose board is
// tilted past max_view_tilt_deg are dropped from `data` (their outcome says
// so); a position's pose is camera_from_luminaire, an intrinsics view's
// camera_from_board. With one view left the principal point is held, at the
// image centre unless the nominal camera started it. Sets `fix_pp`.
Params StartParams(const InitialCamera& start, const CaptureManifest* capture, const CalibrateOptions& options,
                   int width, int height, std::vector<ViewData>& data, bool& fix_pp, CalibrateSummary& summary);

// Step 5: the lens ladder under free poses. Each rung starts from the last
// accepted one and is accepted if it lowers the held-out RMS by more than
// LadderMargin, its new coefficients are significant and its distortion
// does not fold inside the observed corners; ladder_patience rejections in a
// row stop the climb. Every rung's score goes to `ladder`.
LensChoice ClimbLensLadder(Context& ctx, const Params& init, bool fix_pp, int width, int height,
                           std::vector<ModelScore>& ladder, CalibrateSummary& summary);

// Step 6: free poses against the parametric gantry, with the chosen lens.
// The gantry is kept if its held-out RMS is within rig_margin of free poses'
// (or the caller fixed it); under free poses a converged gantry fit is kept
// as the predictor of positions without a usable view. Appends the choice to
// `choice` and the gantry's score to `ladder`.
RigChoice ChooseRig(Context& ctx, Rung lens_choice, bool fix_pp, bool some_position_unseen, int width, int height,
                    std::string& choice, std::vector<ModelScore>& ladder, CalibrateSummary& summary);

// Step 7: the chosen model's camera, gantry and residual statistics into `c`.
void FillModel(const Rung& chosen, const CaptureManifest* capture, int width, int height, Calibration& c);

// Step 8: each input view's outcome under the chosen model (used or not, its
// residual RMS) and the counts.
void FillViewOutcomes(const Context& ctx, const Rung& chosen, const std::vector<int>& view_of_input,
                      CalibrateSummary& summary);

// Step 9: the global parameters' names and, with a covariance, their
// covariance. Returns each global's index into the ambient vector.
std::vector<int> FillGlobalCovariance(const Rung& chosen, bool have_cov, Calibration& c);

// Step 10: every capture position's pose, in the manifest's order: from its
// own view, from the parametric gantry, or predicted by the gantry fitted
// under free poses (marked predicted; step 11 decides whether to trust it).
// Returns, per position, why a predicted one has no view.
std::vector<std::string> FillPositions(const std::vector<ViewData>& data, const CaptureManifest& capture,
                                       const Rung& chosen, const CheckedViews& checked,
                                       const std::vector<int>& view_of_input, const std::vector<int>& index,
                                       bool have_cov,
                                       const std::optional<std::array<double, kGantrySize>>& gantry_predictor,
                                       const CalibrateSummary& summary, Calibration& c);

// Step 11: the poses the free-poses gantry predicted are kept, with the free
// poses' scatter about that gantry as their covariance, if the scatter is
// within max_predicted_scatter_deg; otherwise they are left out. Appends the
// outcome to `choice`.
void TrustPredictedPoses(const CaptureManifest& capture, const std::array<double, kGantrySize>& gantry_predictor,
                         const std::vector<std::string>& unseen_reason, const CalibrateOptions& options, bool have_cov,
                         std::string& choice, Calibration& c);

// Step 12: whether the calibration is usable: the final solve converged and,
// with a covariance, every parameter is observable and the focal length and
// principal point are within their limits; then the projection and ray
// uncertainty at the working distance (the arm length, or the views' median).
bool AssessUncertainty(const Context& ctx, const Rung& chosen, const CaptureManifest* capture, int width, int height,
                       Calibration& c, CalibrateSummary& summary);

}  // namespace nfp::calibration::internal
