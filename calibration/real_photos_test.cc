// Calibration on real photographs (calibration/testdata/opencv_left/:
// OpenCV's own left01..left14.jpg, a printed 9 x 6 chessboard, 8-bit JPEG),
// against OpenCV's detectors and cv::calibrateCamera on the same photos, as
// independent truth. Nothing here is simulated.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "nfp/calibration/calibrate.h"
#include "nfp/calibration/detect.h"
#include "real_photos_common.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;
using real_photos::kNames;
using real_photos::OpenCvCalibration;
using real_photos::Record;

const fs::path kPhotos = fs::path(NFP_CALIBRATION_TESTDATA_DIR) / "opencv_left";

const cv::Size kInnerCorners(9, 6);
constexpr double kSquare_m = 0.025;  // unknown for these photos; scales poses only

// OpenCV on its own: the detectors on the photo as it is, and the corners
// its calibration tutorial uses (classic + cornerSubPix 11 x 11), SB's where
// only SB finds the board. Empty when neither finds it.
std::vector<cv::Point2f> OpenCvCorners(const cv::Mat& grey) {
  std::vector<cv::Point2f> classic, sb;
  if (cv::findChessboardCorners(grey, kInnerCorners, classic, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    cv::cornerSubPix(grey, classic, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.001));
    return classic;
  }
  if (cv::findChessboardCornersSB(grey, kInnerCorners, sb, cv::CALIB_CB_EXHAUSTIVE)) return sb;
  return {};
}

class RealPhotos : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    views_ = DetectImageFolder(kPhotos, acquisition::CalibrationBoard::Chessboard(9, 6, kSquare_m), DetectOptions{});
  }
  static std::vector<ViewObservations> views_;
};
std::vector<ViewObservations> RealPhotos::views_;

// The case: 3 of these 13 were dropped ("board not found" twice,
// "saturated" once for white squares at 255). Every photo in which any
// OpenCV detector finds the board must be used, with its corners.
TEST_F(RealPhotos, EveryViewAnyOpenCvDetectorFindsIsUsed) {
  const std::vector<fs::path> photos = real_photos::Photos(kPhotos);
  ASSERT_EQ(photos.size(), views_.size());
  ASSERT_EQ(photos.size(), 13u);
  int found_by_opencv = 0;
  for (size_t i = 0; i < photos.size(); ++i) {
    const cv::Mat grey = cv::imread(photos[i].string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(grey.empty()) << photos[i];
    if (OpenCvCorners(grey).empty()) continue;
    ++found_by_opencv;
    EXPECT_TRUE(views_[i].usable) << views_[i].image << ": " << views_[i].reason;
    EXPECT_GE(views_[i].ids.size(), 50u) << views_[i].image;  // of 54; refinement may drop a few
  }
  EXPECT_EQ(found_by_opencv, 13);  // the data: OpenCV finds the board in all of them
  real_photos::RecordUse(photos.size(), found_by_opencv, views_);
}

// cv::calibrateCamera with its default model (k1, k2, p1, p2, k3) on the
// corners `image` of 9 x 6 boards.
OpenCvCalibration CalibrateCamera(const std::vector<std::vector<cv::Point2f>>& image, cv::Size size) {
  std::vector<cv::Point3f> board;
  for (int k = 0; k < kInnerCorners.area(); ++k) {
    board.emplace_back(static_cast<float>((k % kInnerCorners.width) * kSquare_m),
                       static_cast<float>((k / kInnerCorners.width) * kSquare_m), 0.0f);
  }
  std::vector<std::vector<cv::Point3f>> object;
  for (const auto& view : image) {
    std::vector<cv::Point3f> o;
    for (size_t i = 0; i < view.size(); ++i) o.push_back(board[i]);
    object.push_back(o);
  }
  cv::Mat k, d, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  const double rms = cv::calibrateCamera(object, image, size, k, d, rvecs, tvecs, std_intrinsics, std_extrinsics,
                                         per_view, 0,
                                         cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 1000, 1e-15));
  return real_photos::FromOpenCv(rms, k, d, std_intrinsics);
}

// nfp with OpenCV's default lens model on the chessboard; it must be usable here.
std::vector<double> NfpWithOpenCvModel(const std::vector<ViewObservations>& views, double* rms_px,
                                       double loss_scale_px = CalibrateOptions{}.robust_loss_scale_px) {
  CalibrateSummary summary;
  const std::vector<double> out = real_photos::NfpWithOpenCvModel(
      views, acquisition::CalibrationBoard::Chessboard(9, 6, kSquare_m), rms_px, &summary, loss_scale_px);
  EXPECT_TRUE(summary.usable) << summary.message;
  return out;
}

// The solver: nfp's corners through nfp's bundle adjustment and through
// cv::calibrateCamera, the same model (OpenCV's default) and a free pose per
// view. With nfp's robust loss made quadratic everywhere (a Huber scale of
// 1e6 px) both minimise the same sum of squared reprojection errors and must
// find the same minimum. (With the default 1-px Huber scale the estimates
// move by 0.1 to 0.2 sigma: a few corners of these photos have residuals
// above 1 px, and the robust loss weighs them down, as it is meant to.)
TEST_F(RealPhotos, BundleAdjustmentMatchesCalibrateCameraOnTheSameCorners) {
  // Both stop at their own convergence tests (Ceres's tolerances,
  // calibrateCamera's here run to 1000 steps or 1e-15): measured 1e-5 sigma
  // apart at most; 1 % of a standard error leaves room for a Ceres version's
  // different stopping point and is far below what separates two models.
  constexpr double kSolverAgreementSigmas = 0.01;
  constexpr double kQuadraticLossScale_px = 1e6;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<ViewObservations> full;  // calibrateCamera wants whole boards in order
  for (const ViewObservations& v : views_) {
    if (!v.usable || v.ids.size() != static_cast<size_t>(kInnerCorners.area())) continue;
    std::vector<cv::Point2f> pts;
    for (const Eigen::Vector2d& p : v.pixels) pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    image.push_back(pts);
    full.push_back(v);
  }
  ASSERT_GE(image.size(), 8u);
  const OpenCvCalibration opencv = CalibrateCamera(image, cv::Size(views_[0].width_px, views_[0].height_px));
  double rms = 0;
  const std::vector<double> mine = NfpWithOpenCvModel(full, &rms, kQuadraticLossScale_px);
  for (int i = 0; i < 9; ++i) {
    std::printf("%-3s nfp %12.6f  calibrateCamera %12.6f  +- %.6f  (%.4f sigma)\n", kNames[i], mine[i],
                opencv.values[i], opencv.sigmas[i], (mine[i] - opencv.values[i]) / opencv.sigmas[i]);
    EXPECT_LE(std::abs(mine[i] - opencv.values[i]), kSolverAgreementSigmas * opencv.sigmas[i]) << kNames[i];
  }
  std::printf("%zu whole views; RMS reprojection: nfp %.4f px, calibrateCamera %.4f px\n", image.size(), rms,
              opencv.rms_px);
  // OpenCV's RMS is per point (both coordinates), nfp's per coordinate.
  EXPECT_NEAR(std::sqrt(2.0) * rms, opencv.rms_px, 1e-3 * opencv.rms_px);
}

// The whole pipeline: nfp (its detectors, refinement and solver) against
// OpenCV's tutorial pipeline (classic detector, cornerSubPix with an
// 11 x 11 half-window, calibrateCamera) on the same photos and model. Their
// corners differ, so the cameras differ by corner noise, which OpenCV's
// standard errors express (computed from its own 0.41 px residuals); each
// intrinsic must agree within kPipelineAgreementSigmas of them, and nfp's
// corners must fit better than OpenCV's (lower residual RMS).
TEST_F(RealPhotos, CalibrationMatchesOpenCvsPipelineWithTheSameModel) {
  // 3 sigma: both estimates carry their own corner errors; 3 is the usual
  // bound for one parameter of two noisy estimates of one camera.
  constexpr double kPipelineAgreementSigmas = 3.0;
  std::vector<std::vector<cv::Point2f>> image;
  cv::Size size;
  for (const fs::path& p : real_photos::Photos(kPhotos)) {
    const cv::Mat grey = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    size = grey.size();
    std::vector<cv::Point2f> corners = OpenCvCorners(grey);
    if (!corners.empty()) image.push_back(std::move(corners));
  }
  const OpenCvCalibration opencv = CalibrateCamera(image, size);
  double rms = 0;
  const std::vector<double> mine = NfpWithOpenCvModel(views_, &rms);
  for (int i = 0; i < 9; ++i) {
    std::printf("%-3s nfp %12.6f  OpenCV %12.6f  +- %.6f  (%.2f sigma)\n", kNames[i], mine[i], opencv.values[i],
                opencv.sigmas[i], (mine[i] - opencv.values[i]) / opencv.sigmas[i]);
    Record(std::string("nfp_") + kNames[i], mine[i]);
    Record(std::string("opencv_") + kNames[i], opencv.values[i]);
    Record(std::string("sigma_") + kNames[i], opencv.sigmas[i]);
    EXPECT_LE(std::abs(mine[i] - opencv.values[i]), kPipelineAgreementSigmas * opencv.sigmas[i]) << kNames[i];
  }
  std::printf("RMS reprojection: nfp %.4f px, OpenCV %.4f px\n", rms, opencv.rms_px);
  Record("rms_nfp_px", rms);  // per coordinate
  Record("rms_opencv_px", opencv.rms_px / std::sqrt(2.0));  // calibrateCamera's is per point
  EXPECT_LT(rms, opencv.rms_px);
}

// The lens ladder on real data: scored as always; where it stops short of
// OpenCV's default model, the comparison says so and what that default
// would change in fx, cx, cy (its own calibration minus the chosen one).
TEST_F(RealPhotos, LadderSaysWhenItsModelDiffersFromOpenCvsDefault) {
  const auto board = acquisition::CalibrationBoard::Chessboard(9, 6, kSquare_m);
  CalibrateOptions options;
  CalibrateSummary summary;
  const Calibration chosen = Calibrate(views_, nullptr, board, options, &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  const OpenCvDefaultComparison cmp = CompareWithOpenCvDefault(chosen, views_, nullptr, board, options);
  std::printf("ladder: %s\n", cmp.differs ? cmp.text.c_str() : "chose OpenCV's default");
  RecordProperty("ladder_lens", LensModelName(chosen.lens_model));
  RecordProperty("ladder_usable", summary.usable ? "yes" : "no");
  RecordProperty("ladder_text", cmp.differs ? cmp.text : "");
  for (const auto& [name, px, sigmas] : {std::tuple{"fx", cmp.fx_change_px, cmp.fx_change_sigmas},
                                          std::tuple{"cx", cmp.cx_change_px, cmp.cx_change_sigmas},
                                          std::tuple{"cy", cmp.cy_change_px, cmp.cy_change_sigmas}}) {
    Record(std::string("change_") + name + "_px", px);
    Record(std::string("change_") + name + "_sigmas", sigmas);
  }
  ASSERT_EQ(cmp.differs, chosen.lens_model != LensModel::kK1K2PK3);
  if (cmp.differs) {
    double rms = 0;
    const std::vector<double> opencv_model = NfpWithOpenCvModel(views_, &rms);
    EXPECT_NEAR(cmp.fx_change_px, opencv_model[0] - chosen.camera.fx, 1e-9);
    EXPECT_NEAR(cmp.cx_change_px, opencv_model[2] - chosen.camera.cx, 1e-9);
    EXPECT_NEAR(cmp.cy_change_px, opencv_model[3] - chosen.camera.cy, 1e-9);
    EXPECT_NE(cmp.text.find(LensModelName(chosen.lens_model)), std::string::npos) << cmp.text;
  }
  // With OpenCV's default chosen there is nothing to say.
  options.lens = LensModel::kK1K2PK3;
  options.rig = RigModel::kFreePoses;
  const Calibration fixed = Calibrate(views_, nullptr, board, options, &summary);
  EXPECT_FALSE(CompareWithOpenCvDefault(fixed, views_, nullptr, board, options).differs);
}

}  // namespace
}  // namespace nfp::calibration
