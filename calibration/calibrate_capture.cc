// CalibrateCapture: detection then calibration of a whole capture. Kept apart
// from calibrate.cc so the solver links without the detector.
#include "nfp/calibration/calibrate.h"

#include <cmath>
#include <cstdio>

namespace nfp::calibration {

Calibration CalibrateCapture(const acquisition::CaptureManifest& capture, const DetectOptions& detect,
                             const CalibrateOptions& options, CalibrateSummary* summary,
                             const CalibrateProgress& progress) {
  options.Validate();
  detect.Validate();
  const std::vector<ViewObservations> views = DetectCapture(capture, detect, [&](int done, int total) {
    if (progress) progress("detect", done, total);
  });
  CalibrateSummary local;
  CalibrateSummary& out = summary ? *summary : local;
  const Calibration c = Calibrate(views, &capture, capture.board, options, &out);
  if (out.usable && !options.lens) out.opencv_default = CompareWithOpenCvDefault(c, views, &capture, capture.board, options);
  return c;
}

OpenCvDefaultComparison CompareWithOpenCvDefault(const Calibration& chosen, const std::vector<ViewObservations>& views,
                                                 const acquisition::CaptureManifest* capture,
                                                 const acquisition::CalibrationBoard& board, CalibrateOptions options) {
  OpenCvDefaultComparison out;
  if (chosen.lens_model == LensModel::kK1K2PK3) return out;
  options.lens = LensModel::kK1K2PK3;
  options.rig = chosen.rig_model;
  options.holdout_folds = 0;
  CalibrateSummary summary;
  const Calibration opencv = Calibrate(views, capture, board, options, &summary);
  out.differs = true;
  out.opencv_default = opencv.camera;
  auto sigma = [&](const std::string& name) {
    for (size_t i = 0; i < chosen.global_names.size(); ++i) {
      if (chosen.global_names[i] == name && chosen.has_covariance()) {
        return std::sqrt(chosen.global_covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)));
      }
    }
    return std::nan("");
  };
  out.fx_change_px = opencv.camera.fx - chosen.camera.fx;
  out.cx_change_px = opencv.camera.cx - chosen.camera.cx;
  out.cy_change_px = opencv.camera.cy - chosen.camera.cy;
  out.fx_change_sigmas = out.fx_change_px / sigma("fx");
  out.cx_change_sigmas = out.cx_change_px / sigma("cx");
  out.cy_change_sigmas = out.cy_change_px / sigma("cy");
  char line[400];
  std::snprintf(line, sizeof line,
                "the ladder chose %s, not OpenCV's default k1k2pk3 (k1, k2, p1, p2, k3); that default would move "
                "fx by %+.3f px (%+.1f sigma), cx by %+.3f px (%+.1f sigma), cy by %+.3f px (%+.1f sigma)%s",
                LensModelName(chosen.lens_model).c_str(), out.fx_change_px, out.fx_change_sigmas, out.cx_change_px,
                out.cx_change_sigmas, out.cy_change_px, out.cy_change_sigmas,
                summary.usable ? "" : " (that calibration itself is not usable)");
  out.text = line;
  return out;
}

}  // namespace nfp::calibration
