// CalibrateCapture: detection then calibration of a whole capture. Kept apart
// from calibrate.cc so the solver links without the detector.
#include "nfp/calibration/calibrate.h"

namespace nfp::calibration {

Calibration CalibrateCapture(const acquisition::CaptureManifest& capture, const DetectOptions& detect,
                             const CalibrateOptions& options, CalibrateSummary* summary,
                             const CalibrateProgress& progress) {
  options.Validate();
  detect.Validate();
  const std::vector<ViewObservations> views = DetectCapture(capture, detect, [&](int done, int total) {
    if (progress) progress("detect", done, total);
  });
  return Calibrate(views, &capture, capture.board, options, summary);
}

}  // namespace nfp::calibration
