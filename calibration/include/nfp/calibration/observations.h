// What board detection found in one image: the seam between detection
// (detect.h) and the solver (calibrate.h). Pixels follow OpenCV's convention:
// integer coordinates are pixel centres, (0, 0) the top-left pixel's centre.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace nfp::calibration {

enum class ViewKind {
  kIntrinsics,  // a board view for intrinsics only (its pose is a nuisance)
  kPosition,    // the target frame of a gantry position (its pose is wanted)
};

// Per-image diagnostics, reported for every image, used or not.
struct ViewDiagnostics {
  int corners_found = 0;
  int corners_possible = 0;
  // Variance of the Laplacian of the stretched 8-bit image over the board
  // (the whole image if not found), times the mean square size / 35 px.
  double sharpness = std::numeric_limits<double>::quiet_NaN();
  // Of the board's pixels at the top code (the whole image if not found):
  // reported, not a reason to drop the view (clipped white squares do not
  // move a corner; see saturated_corners).
  double saturated_fraction = 0;
  // Corners whose own value (the saddle between the squares, mid-grey)
  // is at the top code: more than half the step there is clipped away, and
  // the corner is dropped. A view loses as many corners, not itself, unless
  // more than max_saturated_fraction of them clip.
  int saturated_corners = 0;
  // Chessboards: which OpenCV detector's corners were kept ("sb":
  // findChessboardCornersSB, "classic": findChessboardCorners + cornerSubPix)
  // and their grid residual before refinement: the RMS distance of each
  // interior corner from where a homography of its 8 neighbours puts it. Of
  // the detectors that find the board, the lower residual wins.
  std::string detector;
  double grid_residual_rms_px = std::numeric_limits<double>::quiet_NaN();
  // Angle between the camera's axis and the board normal, from a PnP with
  // the nominal camera (NaN when not computed): near 90 is edge-on.
  double board_tilt_deg = std::numeric_limits<double>::quiet_NaN();
  double refine_shift_rms_px = std::numeric_limits<double>::quiet_NaN();  // sub-pixel refinement's moves
  int corners_dropped = 0;  // found, then left out: the refinement moved them too far
  int markers_found = 0;    // ChArUco: decoded markers (after refineDetectedMarkers)
  // Chessboard whose pattern looks the same turned 180 degrees (inner corners
  // cols + rows even) or 90 degrees (square): the numbering could not be told
  // from the image. Positions resolve it with the nominal pose; an intrinsics
  // view keeps a consistent numbering (the same object points either way).
  bool orientation_ambiguous = false;
  // kPosition: RMS distance of the found corners from where the nominal
  // camera and nominal gantry pose put them (NaN otherwise). Gantry and lens
  // errors make it a few pixels; a wrong numbering makes it hundreds.
  double nominal_offset_rms_px = std::numeric_limits<double>::quiet_NaN();
};

// Why detection found a view unusable, beside ViewObservations::reason's
// words: programs and tests read these, people the words.
enum class DetectionFault : uint8_t {
  kBoardNotFound,   // no corner found
  kTooFewCorners,   // fewer than DetectOptions::min_corners
  kSaturated,       // too many corners clipped
  kBlurred,         // sharpness below DetectOptions::min_sharpness
  kEdgeOn,          // board tilt beyond DetectOptions::max_board_tilt_deg
};

struct ViewObservations {
  std::string image;      // the file, as the manifest (or the folder listing) names it
  ViewKind kind = ViewKind::kIntrinsics;
  int position = -1;      // kPosition: index into CaptureManifest::positions
  int width_px = 0, height_px = 0;
  // Board corner ids: indices into CalibrationBoard::corners_in_board()
  // (chessboard: row-major k; ChArUco: the chessboard corner id). Same
  // length as pixels, ascending, no duplicates.
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> pixels;
  bool usable = false;
  std::string reason;     // why not usable: "board not found", "12 corners < 20", "edge-on (84 deg)" ...
  std::vector<DetectionFault> faults;  // the same, one code each, in the order `reason` names them
  ViewDiagnostics diagnostics;
};

}  // namespace nfp::calibration
