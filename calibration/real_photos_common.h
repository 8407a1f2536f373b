// What the real-photo suites (real_photos_test.cc: chessboard,
// real_charuco_photos_test.cc: ChArUco) share: the photos of a folder, the
// figures they record for scripts/detection_doc.py, OpenCV's calibration
// as they read it, and nfp's calibration with OpenCV's default lens model.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "nfp/calibration/calibrate.h"
#include "nfp/calibration/detect.h"

namespace nfp::calibration::real_photos {

// The .jpg files of `dir`, sorted by name.
inline std::vector<std::filesystem::path> Photos(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".jpg") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A figure scripts/detection_doc.py puts in docs/calibration-detection.md
// (gtest's --gtest_output=json carries it).
inline void Record(const std::string& key, double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  ::testing::Test::RecordProperty(key, text);
}

// How many photos there are, in how many OpenCV finds the board, how many
// views nfp uses and with how many corners.
inline void RecordUse(size_t photos, int found_by_opencv, const std::vector<ViewObservations>& views) {
  int used = 0, corners = 0;
  for (const ViewObservations& v : views) used += v.usable, corners += v.usable ? static_cast<int>(v.ids.size()) : 0;
  Record("photos", static_cast<double>(photos));
  Record("found_by_opencv", found_by_opencv);
  Record("used_by_nfp", used);
  Record("corners_used", corners);
}

// The intrinsics in the order of kNames: OpenCV's default model.
inline const char* const kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};

struct OpenCvCalibration {
  double rms_px = 0;
  double values[9];  // fx fy cx cy k1 k2 p1 p2 k3
  double sigmas[9];  // OpenCV's standard errors
};

// From what cv::calibrateCamera(Charuco) returns: its RMS, camera matrix,
// distortion and intrinsics' standard deviations.
inline OpenCvCalibration FromOpenCv(double rms_px, const cv::Mat& k, const cv::Mat& d, const cv::Mat& std_intrinsics) {
  OpenCvCalibration out;
  out.rms_px = rms_px;
  const double v[] = {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2), d.at<double>(0),
                      d.at<double>(1),    d.at<double>(2),    d.at<double>(3),    d.at<double>(4)};
  for (int i = 0; i < 9; ++i) out.values[i] = v[i], out.sigmas[i] = std_intrinsics.at<double>(i);
  return out;
}

// nfp's calibration with OpenCV's default lens model and a free pose per
// view (calibrateCamera's problem), its intrinsics in kNames' order.
// Whether nfp calls it usable is the caller's question (`summary`).
inline std::vector<double> NfpWithOpenCvModel(const std::vector<ViewObservations>& views,
                                              const acquisition::CalibrationBoard& board, double* rms_px,
                                              CalibrateSummary* summary,
                                              double loss_scale_px = CalibrateOptions{}.robust_loss_scale_px) {
  CalibrateOptions options;
  options.robust_loss_scale_px = loss_scale_px;
  options.lens = LensModel::kK1K2PK3;
  options.rig = RigModel::kFreePoses;
  options.holdout_folds = 0;
  const Calibration c = Calibrate(views, nullptr, board, options, summary);
  *rms_px = c.residual_rms_px;
  return {c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy, c.camera.distortion[0], c.camera.distortion[1],
          c.camera.distortion[2], c.camera.distortion[3], c.camera.distortion[4]};
}

}  // namespace nfp::calibration::real_photos
