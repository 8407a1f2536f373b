// A camera calibration: the lens (intrinsics and distortion), the pose of the
// camera at every gantry position, how sure we are of them, and how the model
// was chosen. Written to and read from calibration.yaml; consumed by
// resampling, which also draws calibrations from the covariance to carry the
// calibration's uncertainty into the light field.
//
// Parameterisation (what the covariance is over):
//   global: fx, fy, cx, cy (pixels), then the free distortion coefficients of
//     the lens model by OpenCV name (k1, k2, p1, p2, k3, k4, k5, k6, s1 .. s4);
//     with the parametric gantry also azimuth_offset_deg, elevation_offset_deg,
//     arm_length_error_m, mount_offset_{x,y,z}_m, mount_tilt_{x,y,z}_deg
//     (acquisition::GantryErrors' meaning, on the nominal gantry geometry);
//   per position (free poses only): rvec (3, radians, added to the rvec) then
//     tvec (3, metres) of camera_from_luminaire.
// With free poses a position's residuals involve only its pose and the global
// parameters, so the covariance is exactly described by the global block, each
// pose's own 6x6 block and its 6 x n_global cross block: pose-pose covariances
// follow as C_ig C_gg^-1 C_gj. Nothing larger is stored.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/gantry.h"

namespace nfp::calibration {

// The lens ladder, simplest first. Each step frees these OpenCV coefficients:
//   kNone: none; kK1: k1; kK1K2: k1 k2; kK1K2P: + p1 p2; kK1K2PK3: + k3;
//   kRational: + k4 k5 k6; kThinPrism: + s1 s2 s3 s4.
enum class LensModel { kNone, kK1, kK1K2, kK1K2P, kK1K2PK3, kRational, kThinPrism };
inline constexpr int kLensModelCount = 7;
// Indices into the 12 OpenCV coefficients that `model` frees, ascending.
std::vector<int> FreeDistortionCoefficients(LensModel model);
// "none", "k1", "k1k2", "k1k2p", "k1k2pk3", "rational", "thin_prism".
std::string LensModelName(LensModel model);
// Inverse of LensModelName; throws nfp::Error naming the choices.
LensModel ParseLensModel(const std::string& name);
// OpenCV's name of coefficient i (0..11): k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4.
const char* DistortionName(int i);

enum class RigModel { kFreePoses, kParametricGantry };
std::string RigModelName(RigModel model);  // "free_poses", "parametric_gantry"
RigModel ParseRigModel(const std::string& name);

// The parametric gantry's unknowns, with acquisition::GantryErrors' meaning
// (no jitter: that is what the free-pose model would absorb).
struct GantryParameters {
  double azimuth_offset_deg = 0;
  double elevation_offset_deg = 0;
  double arm_length_error_m = 0;
  Eigen::Vector3d mount_offset_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d mount_tilt_deg = Eigen::Vector3d::Zero();
};

struct PositionCalibration {
  int index = 0;               // the manifest's position index
  acquisition::GantryAngles nominal_angles;
  bool used = false;           // false: no pose (the view was left out); see reason
  // The pose comes from the fitted gantry, not from this position's own view
  // (its board was not usable); with free poses its covariance is the scatter
  // of the free poses about the gantry, uncorrelated with the globals.
  bool predicted = false;
  std::string reason;          // why left out
  acquisition::Pose camera_from_luminaire;
  int corners = 0;             // observations used
  double rms_px = std::numeric_limits<double>::quiet_NaN();  // reprojection RMS of this view
};

// One rung of the model ladder, as tried.
struct ModelScore {
  LensModel lens = LensModel::kNone;
  RigModel rig = RigModel::kFreePoses;
  int parameters = 0;          // free global parameters
  double train_rms_px = std::numeric_limits<double>::quiet_NaN();
  double holdout_rms_px = std::numeric_limits<double>::quiet_NaN();  // on held-out views
  double max_significance = std::numeric_limits<double>::quiet_NaN();  // min over new coefficients of |value| / sigma
  bool monotonic = true;       // distortion radially monotonic over the image
  bool accepted = false;
  std::string verdict;         // why accepted or not, in words
  double seconds = 0;
};

struct Calibration {
  LensModel lens_model = LensModel::kNone;
  RigModel rig_model = RigModel::kFreePoses;
  acquisition::CameraIntrinsics camera;
  acquisition::GantryGeometry nominal_gantry;  // the base of the parametric model
  GantryParameters gantry;                     // parametric gantry only
  std::vector<PositionCalibration> positions;  // one per manifest position, in its order

  // Uncertainty (see the header comment). Empty when unknown (a calibration
  // taken as given, e.g. the truth or the nominal rig).
  std::vector<std::string> global_names;
  Eigen::MatrixXd global_covariance;
  // Free poses: one per entry of `positions` (zero for unused ones).
  std::vector<Eigen::Matrix<double, 6, 6>> pose_covariance;
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> pose_global_covariance;

  // Residual statistics over the used observations (pixels).
  int observations = 0;        // corner observations (2 residuals each)
  int degrees_of_freedom = 0;  // residuals minus free parameters
  double residual_rms_px = std::numeric_limits<double>::quiet_NaN();
  double residual_sigma_px = std::numeric_limits<double>::quiet_NaN();  // sqrt(SSR / dof), per coordinate
  // Projection uncertainty at the working distance (RMS over the image, pixels)
  // and the matching ray uncertainty there (millimetres), from the covariance.
  double projection_sigma_px = std::numeric_limits<double>::quiet_NaN();
  double ray_sigma_mm = std::numeric_limits<double>::quiet_NaN();

  std::vector<ModelScore> ladder;  // every rung tried, in order
  std::string choice;              // why the chosen model, in words

  bool has_covariance() const { return global_covariance.size() > 0; }
  // The global parameter vector in the order of global_names.
  Eigen::VectorXd GlobalParameters() const;
};

// The names of the global parameters of a model, in order (header comment).
std::vector<std::string> GlobalParameterNames(LensModel lens, RigModel rig);

// The poses the parametric gantry gives for each entry of c.positions (its
// nominal angles on c.nominal_gantry, moved by c.gantry): the model behind
// acquisition::TrueCameraFromLuminaire without jitter.
std::vector<acquisition::Pose> GantryPoses(const Calibration& c);

// A calibration taken as given (truth or nominal): these intrinsics and poses,
// every position used, no covariance. `angles` may be empty.
Calibration KnownCalibration(const acquisition::CameraIntrinsics& camera,
                             const std::vector<acquisition::Pose>& camera_from_luminaire,
                             const std::vector<acquisition::GantryAngles>& angles = {});

// `base` with its global parameters replaced by `global` and, for free poses,
// each used position's pose moved by `pose_delta[i]` (rvec then tvec; may be
// empty: no move). With the parametric gantry the poses are recomputed from
// the nominal angles. Throws nfp::Error if sizes disagree with global_names.
Calibration WithParameters(const Calibration& base, const Eigen::VectorXd& global,
                           const std::vector<Eigen::Matrix<double, 6, 1>>& pose_delta = {});

// `count` calibrations drawn from the Gaussian N(estimate, covariance) with a
// seeded, portable generator (acquisition::PortableNormal): the global
// parameters from their block, then each pose conditionally on them. Throws
// nfp::Error if `c` has no covariance or it is not positive semi-definite.
std::vector<Calibration> SampleCalibrations(const Calibration& c, int count, uint64_t seed);

// calibration.yaml: readable by cv::FileStorage and plain YAML readers (the
// layout of truth/camera_poses.yaml: matrices as {rows, cols, dt, data}).
// Writes atomically; Read throws nfp::Error naming file, line and field.
inline constexpr int kCalibrationFormatVersion = 1;
std::string FormatCalibrationYaml(const Calibration& c);
void WriteCalibrationYaml(const std::filesystem::path& path, const Calibration& c);
Calibration ReadCalibrationYaml(const std::filesystem::path& path);

}  // namespace nfp::calibration
