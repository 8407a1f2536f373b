// Calibration on real ChArUco photographs (calibration/testdata/opencv_charuco/:
// OpenCV's own tutorial photos of a printed 5 x 7 ChArUco board, 8-bit
// colour JPEG, one of them with the board partly covered), against
// OpenCV's ChArUco pipeline (detectMarkers, interpolateCornersCharuco,
// calibrateCameraCharuco) on the same photos and the same lens model, as
// independent truth. Nothing here is simulated.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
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

const fs::path kPhotos = fs::path(NFP_CALIBRATION_TESTDATA_DIR) / "opencv_charuco";
// The board as OpenCV's tutorial states it (-w=5 -h=7 -sl=0.04 -ml=0.02
// -d=10); the printed lengths are not known, their ratio is (it is what
// the marker masks need), and the square length scales poses only.
constexpr int kSquaresX = 5, kSquaresY = 7;
constexpr double kSquare_m = 0.04, kMarker_m = 0.02;
const char* const kDictionary = "DICT_6X6_250";
constexpr int kInnerCorners = (kSquaresX - 1) * (kSquaresY - 1);  // 24
// The partly covered board: a computer mouse over its lower right part.
const char* const kOccluded = "chocclusion_original.jpg";

acquisition::CalibrationBoard Board() {
  return acquisition::CalibrationBoard::Charuco(kSquaresX, kSquaresY, kSquare_m, kMarker_m, kDictionary);
}

cv::Ptr<cv::aruco::CharucoBoard> OpenCvBoard() {
  return cv::aruco::CharucoBoard::create(kSquaresX, kSquaresY, static_cast<float>(kSquare_m),
                                         static_cast<float>(kMarker_m),
                                         cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_250));
}

// OpenCV on its own, as its calibrate_camera_charuco sample runs it with
// its refind strategy (-rs): markers on the photo as it is, those the board
// layout recovers (refineDetectedMarkers), then the interpolated (and
// cornerSubPix-refined) ChArUco corners. Empty when no marker is found.
struct OpenCvView {
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
};
OpenCvView OpenCvCorners(const cv::Mat& image) {
  const cv::Ptr<cv::aruco::CharucoBoard> board = OpenCvBoard();
  std::vector<std::vector<cv::Point2f>> markers;
  std::vector<int> marker_ids;
  std::vector<std::vector<cv::Point2f>> rejected;
  cv::aruco::detectMarkers(image, board->dictionary, markers, marker_ids, cv::aruco::DetectorParameters::create(),
                           rejected);
  OpenCvView out;
  if (marker_ids.empty()) return out;
  cv::aruco::refineDetectedMarkers(image, board.staticCast<cv::aruco::Board>(), markers, marker_ids, rejected);
  cv::aruco::interpolateCornersCharuco(markers, marker_ids, image, board, out.corners, out.ids);
  return out;
}

class RealCharucoPhotos : public testing::Test {
 protected:
  static void SetUpTestSuite() { views_ = DetectImageFolder(kPhotos, Board(), DetectOptions{}); }
  static std::vector<ViewObservations> views_;
};
std::vector<ViewObservations> RealCharucoPhotos::views_;

// Every photo in which OpenCV finds the board is used, with the corners
// OpenCV finds; the covered board gives its visible part, every corner
// with its own id (the markers name them: no ambiguity), at OpenCV's place.
TEST_F(RealCharucoPhotos, EveryViewOpenCvFindsIsUsedPartialBoardsIncluded) {
  // Of the corners OpenCV interpolates, nfp may drop those whose refinement
  // leaves the corner's basin (detect.h); one in eight at most.
  constexpr double kMaxDroppedShare = 0.125;
  // nfp's corners against OpenCV's, less OpenCV 4.6's +0.5 px bias in x
  // and y (pinned in acquisition/board_test.cc): what is left is both
  // refinements' noise (RMS residuals 0.12 and 0.13 px per coordinate
  // here; measured 0.36 px at worst, 0.96 px without the bias taken off,
  // which these real photos thus show too). 0.6 px is far below a
  // misnumbered corner (a square, 45 px here).
  constexpr double kOpenCV46Bias_px = 0.5;
  constexpr double kSameCornerTolerance_px = 0.6;
  const std::vector<fs::path> photos = real_photos::Photos(kPhotos);
  ASSERT_EQ(photos.size(), views_.size());
  ASSERT_EQ(photos.size(), 5u);
  int found_by_opencv = 0;
  for (size_t i = 0; i < photos.size(); ++i) {
    const cv::Mat image = cv::imread(photos[i].string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << photos[i];
    const OpenCvView opencv = OpenCvCorners(image);
    if (opencv.ids.size() < static_cast<size_t>(DetectOptions{}.min_corners)) continue;
    ++found_by_opencv;
    const ViewObservations& v = views_[i];
    EXPECT_TRUE(v.usable) << v.image << ": " << v.reason;
    std::map<int, cv::Point2f> theirs;
    for (size_t k = 0; k < opencv.ids.size(); ++k) theirs[opencv.ids[k]] = opencv.corners[k];
    int shared = 0;
    double farthest = 0;
    for (size_t k = 0; k < v.ids.size(); ++k) {
      const auto it = theirs.find(v.ids[k]);
      ASSERT_NE(it, theirs.end()) << v.image << ": corner " << v.ids[k] << " that OpenCV does not find";
      ++shared;
      const double d = std::hypot(v.pixels[k].x() - (it->second.x - kOpenCV46Bias_px),
                                  v.pixels[k].y() - (it->second.y - kOpenCV46Bias_px));
      farthest = std::max(farthest, d);
      EXPECT_LT(d, kSameCornerTolerance_px) << v.image << " corner " << v.ids[k];
    }
    EXPECT_GE(shared, static_cast<int>(std::ceil((1 - kMaxDroppedShare) * static_cast<double>(theirs.size()))))
        << v.image;
    std::printf("%-26s OpenCV %2zu corners, nfp %2zu (%d dropped by refinement), farthest from OpenCV's "
                "(less its bias) %.2f px\n",
                v.image.c_str(), theirs.size(), v.ids.size(), v.diagnostics.corners_dropped, farthest);
    if (photos[i].filename() == kOccluded) {
      EXPECT_LT(v.ids.size(), static_cast<size_t>(kInnerCorners));  // a partial board, used
    } else {
      EXPECT_EQ(theirs.size(), static_cast<size_t>(kInnerCorners));  // the data: whole boards
    }
  }
  EXPECT_EQ(found_by_opencv, 5);  // the data: OpenCV finds the board in all of them
  real_photos::RecordUse(photos.size(), found_by_opencv, views_);
}

// cv::aruco::calibrateCameraCharuco with OpenCV's default model (k1, k2,
// p1, p2, k3), run to convergence.
OpenCvCalibration CalibrateCameraCharuco(const std::vector<OpenCvView>& views, cv::Size size) {
  std::vector<cv::Mat> corners, ids;
  for (const OpenCvView& v : views) {
    corners.push_back(cv::Mat(v.corners).clone());
    ids.push_back(cv::Mat(v.ids).clone());
  }
  cv::Mat k, d, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  const double rms = cv::aruco::calibrateCameraCharuco(
      corners, ids, OpenCvBoard(), size, k, d, rvecs, tvecs, std_intrinsics, std_extrinsics, per_view, 0,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 1000, 1e-15));
  return real_photos::FromOpenCv(rms, k, d, std_intrinsics);
}

// nfp with OpenCV's default lens model on the ChArUco board (see
// ExpectUsableAsOpenCvsOwnSigmasSay for whether it is usable).
std::vector<double> NfpWithOpenCvModel(const std::vector<ViewObservations>& views, double* rms_px,
                                       CalibrateSummary* summary,
                                       double loss_scale_px = CalibrateOptions{}.robust_loss_scale_px) {
  return real_photos::NfpWithOpenCvModel(views, Board(), rms_px, summary, loss_scale_px);
}

// Five photos from similar directions do not pin the focal length down:
// nfp calls a calibration unusable when sigma(fx) / fx exceeds
// CalibrateOptions::max_focal_sigma_rel (1 %). OpenCV's own standard error
// on the same problem must then say the same; the verdict follows the data,
// not the solver.
void ExpectUsableAsOpenCvsOwnSigmasSay(const CalibrateSummary& summary, const OpenCvCalibration& opencv) {
  const double limit = CalibrateOptions{}.max_focal_sigma_rel;
  const double opencv_rel = opencv.sigmas[0] / opencv.values[0];
  bool focal_unobservable = false;
  for (const Degradation& d : summary.degradations) focal_unobservable |= d.code == DegradationCode::kFocalUnobservable;
  std::printf("sigma(fx) / fx: OpenCV %.2f %% (nfp's limit %.0f %%); nfp: %s\n", 100 * opencv_rel, 100 * limit,
              summary.message.c_str());
  EXPECT_EQ(focal_unobservable, opencv_rel > limit) << summary.message;
  Record("opencv_focal_sigma_rel", opencv_rel);
  testing::Test::RecordProperty("nfp_usable", summary.usable ? "yes" : "no");
}

// The solver: nfp's corners (partial board included) through nfp's bundle
// adjustment and through calibrateCameraCharuco, with nfp's robust loss
// made quadratic: one problem, one minimum.
TEST_F(RealCharucoPhotos, BundleAdjustmentMatchesCalibrateCameraCharucoOnTheSameCorners) {
  // As for the chessboard photos (real_photos_test.cc): both solvers stop
  // at their own convergence tests; 1 % of a standard error is far below
  // what separates two models.
  constexpr double kSolverAgreementSigmas = 0.01;
  constexpr double kQuadraticLossScale_px = 1e6;
  std::vector<OpenCvView> same;
  for (const ViewObservations& v : views_) {
    ASSERT_TRUE(v.usable) << v.image;
    OpenCvView o;
    for (size_t k = 0; k < v.ids.size(); ++k) {
      o.ids.push_back(v.ids[k]);
      o.corners.emplace_back(static_cast<float>(v.pixels[k].x()), static_cast<float>(v.pixels[k].y()));
    }
    same.push_back(o);
  }
  const OpenCvCalibration opencv = CalibrateCameraCharuco(same, cv::Size(views_[0].width_px, views_[0].height_px));
  double rms = 0;
  CalibrateSummary summary;
  const std::vector<double> mine = NfpWithOpenCvModel(views_, &rms, &summary, kQuadraticLossScale_px);
  ExpectUsableAsOpenCvsOwnSigmasSay(summary, opencv);
  for (int i = 0; i < 9; ++i) {
    std::printf("%-3s nfp %12.6f  calibrateCameraCharuco %12.6f  +- %.6f  (%.4f sigma)\n", kNames[i], mine[i],
                opencv.values[i], opencv.sigmas[i], (mine[i] - opencv.values[i]) / opencv.sigmas[i]);
    EXPECT_LE(std::abs(mine[i] - opencv.values[i]), kSolverAgreementSigmas * opencv.sigmas[i]) << kNames[i];
  }
  std::printf("%zu views; RMS reprojection: nfp %.4f px, calibrateCameraCharuco %.4f px\n", same.size(), rms,
              opencv.rms_px);
  EXPECT_NEAR(std::sqrt(2.0) * rms, opencv.rms_px, 1e-3 * opencv.rms_px);  // per coordinate vs per point
}

// The whole pipeline against OpenCV's: its corners through
// calibrateCameraCharuco, nfp's through nfp, the same photos and model.
// OpenCV 4.6's corners are shifted by +0.5 px in x and y (see above), which
// moves its principal point by as much; nfp's refinement has no such bias.
// So cx and cy are compared after that half pixel, and every intrinsic must
// agree within kPipelineAgreementSigmas of OpenCV's standard errors.
TEST_F(RealCharucoPhotos, CalibrationMatchesOpenCvsCharucoPipelineWithTheSameModel) {
  constexpr double kPipelineAgreementSigmas = 3.0;  // two noisy estimates of one camera
  constexpr double kOpenCV46Bias_px = 0.5;          // acquisition/board_test.cc pins it
  std::vector<OpenCvView> theirs;
  cv::Size size;
  for (const fs::path& p : real_photos::Photos(kPhotos)) {
    const cv::Mat image = cv::imread(p.string(), cv::IMREAD_COLOR);
    size = image.size();
    OpenCvView v = OpenCvCorners(image);
    if (v.ids.size() >= static_cast<size_t>(DetectOptions{}.min_corners)) theirs.push_back(std::move(v));
  }
  const OpenCvCalibration opencv = CalibrateCameraCharuco(theirs, size);
  double rms = 0;
  CalibrateSummary summary;
  const std::vector<double> mine = NfpWithOpenCvModel(views_, &rms, &summary);
  for (int i = 0; i < 9; ++i) {
    const double expected = opencv.values[i] - (i == 2 || i == 3 ? kOpenCV46Bias_px : 0.0);
    std::printf("%-3s nfp %12.6f  OpenCV %12.6f  +- %.6f  (%.2f sigma, after the bias)\n", kNames[i], mine[i],
                opencv.values[i], opencv.sigmas[i], (mine[i] - expected) / opencv.sigmas[i]);
    EXPECT_LE(std::abs(mine[i] - expected), kPipelineAgreementSigmas * opencv.sigmas[i]) << kNames[i];
    Record(std::string("nfp_") + kNames[i], mine[i]);
    Record(std::string("opencv_") + kNames[i], opencv.values[i]);
    Record(std::string("sigma_") + kNames[i], opencv.sigmas[i]);
  }
  std::printf("RMS reprojection: nfp %.4f px, OpenCV %.4f px\n", rms, opencv.rms_px);
  Record("rms_nfp_px", rms);
  Record("rms_opencv_px", opencv.rms_px / std::sqrt(2.0));
  EXPECT_LT(rms, opencv.rms_px);
}

// The lens ladder on these photos, as on the chessboard ones: where it
// stops short of OpenCV's default model, the comparison says so and gives
// what that default changes in fx, cx, cy (its calibration minus the chosen).
TEST_F(RealCharucoPhotos, LadderSaysWhenItsModelDiffersFromOpenCvsDefault) {
  CalibrateOptions options;
  CalibrateSummary summary;
  const Calibration chosen = Calibrate(views_, nullptr, Board(), options, &summary);
  std::printf("ladder summary: %s\n", summary.message.c_str());
  const OpenCvDefaultComparison cmp = CompareWithOpenCvDefault(chosen, views_, nullptr, Board(), options);
  std::printf("ladder: %s (%s)\n", LensModelName(chosen.lens_model).c_str(),
              cmp.differs ? cmp.text.c_str() : "OpenCV's default");
  RecordProperty("ladder_lens", LensModelName(chosen.lens_model));
  RecordProperty("ladder_usable", summary.usable ? "yes" : "no");
  RecordProperty("ladder_text", cmp.differs ? cmp.text : "");
  Record("change_fx_px", cmp.fx_change_px);
  Record("change_cx_px", cmp.cx_change_px);
  Record("change_cy_px", cmp.cy_change_px);
  ASSERT_EQ(cmp.differs, chosen.lens_model != LensModel::kK1K2PK3);
  if (cmp.differs) {
    double rms = 0;
    CalibrateSummary opencv_summary;
    const std::vector<double> opencv_model = NfpWithOpenCvModel(views_, &rms, &opencv_summary);
    // The same solve run twice: Ceres's threaded sums differ in the last
    // bits (5e-9 px measured on these weakly determined views).
    constexpr double kSameSolve_px = 1e-6;
    EXPECT_NEAR(cmp.fx_change_px, opencv_model[0] - chosen.camera.fx, kSameSolve_px);
    EXPECT_NEAR(cmp.cx_change_px, opencv_model[2] - chosen.camera.cx, kSameSolve_px);
    EXPECT_NEAR(cmp.cy_change_px, opencv_model[3] - chosen.camera.cy, kSameSolve_px);
    EXPECT_NE(cmp.text.find(LensModelName(chosen.lens_model)), std::string::npos) << cmp.text;
  }
}

}  // namespace
}  // namespace nfp::calibration
