// Finding the calibration board in images: chessboards with OpenCV's
// findChessboardCornersSB and the classic findChessboardCorners (the more
// accurate of those that find the board is kept), ChArUco boards with cv::aruco (markers, then the
// interpolated chessboard corners), every corner refined to sub-pixel
// accuracy. Each image gets diagnostics, and images with too few corners,
// blur, saturation or the board edge-on are marked unusable with the reason;
// none is silently used or silently dropped.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "nfp/acquisition/board.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/observations.h"

namespace nfp::calibration {

struct DetectOptions {
  int min_corners = 12;               // fewer: unusable
  // Below: blurred. The variance of the Laplacian over the board (8-bit
  // stretched image) times square_px / 35 (see docs/calibration-detection.md):
  // simulated frames give 4000 to 21000, a 2-px Gaussian blur about 170.
  double min_sharpness = 300;
  // Of the corners found, the share whose own value is at the top code
  // (ViewDiagnostics::saturated_corners; such corners are dropped): more, and
  // the view is unusable (overexposed). Clipped white squares alone never
  // count: a monotone response, clipping included, keeps an ideal corner's
  // point symmetry and so its refined position (measured: 4x overexposure
  // moves corners by 0.04 px RMS, less than the detector's own error).
  double max_saturated_fraction = 0.02;
  double max_board_tilt_deg = 75;     // steeper (more edge-on): unusable
  bool refine_corners = true;         // sub-pixel refinement after detection
  // The refinement: Forstner's criterion (cornerSubPix's) over the corner's
  // squares with the ChArUco markers masked out; false: cv::cornerSubPix with
  // a square window that fits between the corner and the markers.
  bool masked_refinement = true;
  int threads = 0;                    // 0: all cores; results do not depend on it
  void Validate() const;              // throws nfp::Error naming the field
};

// (done, total) images; called from the worker threads, one call at a time.
using DetectProgress = std::function<void(int done, int total)>;

// Every intrinsics view and every position's target frame of a capture, in
// manifest order (intrinsics first). 16-bit PNG frames are read with the
// manifest's sample shift. Throws nfp::Error naming the file for an image that
// cannot be read or whose size differs from the camera's.
std::vector<ViewObservations> DetectCapture(const acquisition::CaptureManifest& capture, const DetectOptions& options,
                                            const DetectProgress& progress = {});

// A plain folder of board photos (8- or 16-bit PNG, JPEG, TIFF; colour is
// converted to grey), as a user calibrating a new camera has: every image
// file in `dir`, sorted by name, as kIntrinsics views. Throws nfp::Error if
// the folder has no images or the images differ in size.
std::vector<ViewObservations> DetectImageFolder(const std::filesystem::path& dir,
                                                const acquisition::CalibrationBoard& board,
                                                const DetectOptions& options, const DetectProgress& progress = {});

// A board from the command line: "chessboard:COLSxROWS:SQUARE_M" (inner
// corners) or "charuco:SQUARES_XxSQUARES_Y:SQUARE_M:MARKER_M:DICTIONARY".
// Throws nfp::Error naming the part that is wrong.
acquisition::CalibrationBoard ParseBoardSpec(const std::string& spec);

}  // namespace nfp::calibration
