// Calibrating a camera and a gantry from board observations: OpenCV's
// calibrateCamera to start, then bundle adjustment in Ceres with a robust
// loss over intrinsics, distortion and the poses (free per position, or a
// parametric gantry), model selection on held-out views, and the covariance
// scaled by the residual variance (see calibration.h for what it is over).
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

struct CalibrateOptions {
  std::optional<LensModel> lens;  // nullopt: climb the ladder (automatic)
  std::optional<RigModel> rig;    // nullopt: choose (automatic); ignored without a capture
  int holdout_folds = 5;          // views are split into this many folds for held-out scores
  double robust_loss_scale_px = 1.0;  // Huber scale
  int threads = 0;                // 0: all cores
  void Validate() const;          // throws nfp::Error naming the field
};

struct CalibrateSummary {
  bool usable = false;            // false: see message; the Calibration must not be used
  std::string message;            // termination and any degradation, in words
  double seconds = 0;
  int views_used = 0;
  int views_dropped = 0;
};

// Calibrates from `views` (detection's output). With `capture` (not null)
// the kPosition views give the gantry poses and the rig model is chosen;
// without, only intrinsics (a plain folder of photos). Throws nfp::Error for
// invalid options, NaN observations, or too few usable views to solve.
Calibration Calibrate(const std::vector<ViewObservations>& views, const acquisition::CaptureManifest* capture,
                      const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                      CalibrateSummary* summary = nullptr);

// Detection then calibration of a whole capture directory's manifest.
using CalibrateProgress = std::function<void(const std::string& stage, int done, int total)>;
Calibration CalibrateCapture(const acquisition::CaptureManifest& capture, const DetectOptions& detect,
                             const CalibrateOptions& options, CalibrateSummary* summary = nullptr,
                             const CalibrateProgress& progress = {});

}  // namespace nfp::calibration
