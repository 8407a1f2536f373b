#include "nfp/calibration/detect.h"

#include <gtest/gtest.h>

#include "nfp/test_support/rig_text.h"
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "detect_truth.h"
#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;
using acquisition::CalibrationBoard;

// Corner accuracy on the simulator's noisy 640 x 480 board frames (12-bit,
// white at ~1500 DN, shot and read noise), RMS over the usable views' corners.
// Measured 0.038 (intrinsics) and 0.051 px (positions) on the default rig;
// the test captures below give 0.051 (ChArUco) and 0.051 px (chessboard).
constexpr double kCornerRms_px = 0.06;  // RMS
// Worst corner: a few grazing corners reach 0.3 px; a wrong id is off by a
// whole square (>= 15 px here).
constexpr double kCornerWorst_px = 0.5;
// OpenCV 4.6's interpolateCornersCharuco is biased by about +0.5 px in x and
// y (acquisition/board_test.cc); unrefined corners show it.
constexpr double kOpenCVCharucoBias_px = 0.5;
constexpr double kBiasTolerance_px = 0.1;  // of the mean over all corners

using test_support::Replace;

// The default rig at 640 x 480 with a few positions: the pole, two at 45
// degrees latitude and two on the equator (the board edge-on), three views.
fs::path TestRig(const fs::path& dir, bool chessboard) {
  std::string text = ReadFile(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml", 1 << 20);
  text = Replace(text, "layout: equal_area", "layout: lat_lon");
  text = Replace(text, "count: 80", "lat_step_deg: 45\n  lon_step_deg: 180");
  text = Replace(text, "views: 12", "views: 3");
  text = Replace(text, "luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.004]");
  if (chessboard) {
    // 9 x 7 inner corners: cols + rows even, so the pattern looks the same
    // turned 180 degrees; the nominal pose must number the positions' corners.
    text = Replace(text, "type: charuco\n  squares_x: 10\n  squares_y: 8\n",
                   "type: chessboard\n  inner_corners_x: 9\n  inner_corners_y: 7\n");
    text = Replace(text, "  marker_length_m: 0.0375\n  dictionary: DICT_5X5_100\n", "");
    text = Replace(text, "tvec_m: [-0.25, -0.2, 0]", "tvec_m: [-0.2, -0.15, 0]");
  }
  const fs::path path = dir / (chessboard ? "rig_chess.yaml" : "rig.yaml");
  WriteFileAtomic(path, text);
  return path;
}

// Each capture is simulated once per process, when a test first needs it
// (CTest runs every test in its own process; a few seconds each).
class DetectCaptureTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("nfp_detect_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static fs::path Simulated(bool chessboard) {
    const fs::path out = dir_ / (chessboard ? "chess" : "charuco");
    if (fs::exists(out)) return out;
    acquisition::SimulateOptions options;
    options.write_truth_light_field = false;
    options.luminance_subsamples_per_axis = 1;
    const fs::path scene = fs::path(NFP_SCENES_DIR) / "lamp.yaml";
    const fs::path rig = TestRig(dir_, chessboard);
    acquisition::SimulateCapture(acquisition::LoadRigSpec(rig), acquisition::LoadScene(scene), rig, scene, out,
                                 options);
    return out;
  }

  static fs::path dir_;
};
fs::path DetectCaptureTest::dir_;

struct Accuracy {
  double rms = 0, worst = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  size_t corners = 0;
};

Accuracy Measure(const acquisition::CaptureManifest& capture, const std::vector<ViewObservations>& views) {
  const auto truth = detect_truth::DetectTruth::Load(capture);
  std::vector<Eigen::Vector2d> e = detect_truth::CornerErrors(capture, truth, views, ViewKind::kIntrinsics, true);
  const auto p = detect_truth::CornerErrors(capture, truth, views, ViewKind::kPosition, true);
  e.insert(e.end(), p.begin(), p.end());
  Accuracy a;
  a.rms = detect_truth::Rms(e);
  a.corners = e.size();
  for (const auto& x : e) a.worst = std::max(a.worst, x.norm()), a.mean += x / static_cast<double>(e.size());
  return a;
}

void ExpectWellFormed(const std::vector<ViewObservations>& views, const CalibrationBoard& board) {
  for (const ViewObservations& v : views) {
    ASSERT_EQ(v.ids.size(), v.pixels.size()) << v.image;
    EXPECT_EQ(v.diagnostics.corners_found, static_cast<int>(v.ids.size())) << v.image;
    EXPECT_EQ(v.diagnostics.corners_possible, static_cast<int>(board.corners_in_board().size()));
    for (size_t k = 0; k < v.ids.size(); ++k) {
      EXPECT_GE(v.ids[k], 0);
      EXPECT_LT(v.ids[k], static_cast<int>(board.corners_in_board().size()));
      if (k > 0) {
        EXPECT_LT(v.ids[k - 1], v.ids[k]) << v.image << ": ids ascending, no duplicates";
      }
    }
    EXPECT_EQ(v.usable, v.reason.empty()) << v.image << ": " << v.reason;
  }
}

TEST_F(DetectCaptureTest, CharucoCornersMatchTheTrueProjectionWithAnyThreadCount) {
  const auto capture = acquisition::ReadCaptureManifest(Simulated(false));
  DetectOptions options;
  options.threads = 2;
  int progress_calls = 0;
  const auto views = DetectCapture(capture, options, [&](int done, int total) {
    ++progress_calls;
    EXPECT_EQ(total, 3 + 5);
    EXPECT_LE(done, total);
  });
  EXPECT_EQ(progress_calls, 8);
  ASSERT_EQ(views.size(), 8u);
  ExpectWellFormed(views, capture.board);
  // Manifest order: intrinsics views, then positions by index.
  EXPECT_EQ(views[0].image, capture.intrinsics[0].file);
  EXPECT_EQ(views[0].kind, ViewKind::kIntrinsics);
  for (int i = 0; i < 5; ++i) {
    const ViewObservations& v = views[static_cast<size_t>(3 + i)];
    EXPECT_EQ(v.kind, ViewKind::kPosition);
    EXPECT_EQ(v.position, i);
    EXPECT_EQ(v.image, capture.positions[static_cast<size_t>(i)].target.file);
    const double latitude = capture.positions[static_cast<size_t>(i)].nominal_angles.latitude_deg;
    if (std::abs(latitude) < 1) {
      // The equator sees the plate edge-on: nothing to find, and it says why.
      EXPECT_FALSE(v.usable);
      EXPECT_EQ(v.faults, std::vector<DetectionFault>{DetectionFault::kBoardNotFound}) << v.reason;
    } else {
      EXPECT_TRUE(v.usable) << v.image << ": " << v.reason;
      // Gantry and lens errors put the board a few pixels from its nominal place.
      EXPECT_LT(v.diagnostics.nominal_offset_rms_px, 30.0);
      EXPECT_NEAR(v.diagnostics.board_tilt_deg, -latitude > 60 ? 0.0 : 45.0, 3.0) << v.image;
    }
  }
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(views[static_cast<size_t>(i)].usable) << views[static_cast<size_t>(i)].reason;
  const Accuracy refined = Measure(capture, views);
  EXPECT_GT(refined.corners, 200u);
  EXPECT_LT(refined.rms, kCornerRms_px);
  EXPECT_LT(refined.worst, kCornerWorst_px);
  std::printf("ChArUco refined: %zu corners, RMS %.4f px, worst %.3f px\n", refined.corners, refined.rms, refined.worst);

  options.refine_corners = false;
  const Accuracy raw = Measure(capture, DetectCapture(capture, options));
  EXPECT_NEAR(raw.mean.x(), kOpenCVCharucoBias_px, kBiasTolerance_px);
  EXPECT_NEAR(raw.mean.y(), kOpenCVCharucoBias_px, kBiasTolerance_px);
  options.refine_corners = true;
  options.masked_refinement = false;
  const Accuracy subpix = Measure(capture, DetectCapture(capture, options));
  std::printf("ChArUco unrefined: RMS %.4f px; cornerSubPix: RMS %.4f px, worst %.3f px\n", raw.rms, subpix.rms,
              subpix.worst);
  EXPECT_LT(refined.rms, subpix.rms);  // the mask is why the refinement is ours

  // The thread count changes nothing (the first run used 2).
  for (int threads : {1, 3}) {
    DetectOptions o;
    o.threads = threads;
    const auto again = DetectCapture(capture, o);
    ASSERT_EQ(again.size(), views.size());
    for (size_t i = 0; i < views.size(); ++i) {
      EXPECT_EQ(again[i].image, views[i].image);
      EXPECT_EQ(again[i].ids, views[i].ids);
      EXPECT_EQ(again[i].pixels, views[i].pixels);
      EXPECT_EQ(again[i].reason, views[i].reason);
    }
  }
}

TEST_F(DetectCaptureTest, SymmetricChessboardIsNumberedByTheNominalPose) {
  const auto capture = acquisition::ReadCaptureManifest(Simulated(true));
  ASSERT_EQ(capture.board.type(), acquisition::BoardType::kChessboard);
  const auto views = DetectCapture(capture, {});
  ExpectWellFormed(views, capture.board);
  const auto truth = detect_truth::DetectTruth::Load(capture);
  const int n = static_cast<int>(capture.board.corners_in_board().size());
  int positions_found = 0;
  std::vector<ViewObservations> numbered;  // intrinsics views renumbered where OpenCV turned them
  for (size_t i = 0; i < views.size(); ++i) {
    ViewObservations v = views[i];
    if (v.ids.empty()) {
      numbered.push_back(v);
      continue;
    }
    EXPECT_TRUE(v.diagnostics.orientation_ambiguous) << v.image;
    if (v.kind == ViewKind::kPosition) {
      ++positions_found;
    } else {
      // Intrinsics views need a consistent numbering only: the board turned
      // 180 degrees has the same object points. Accept either, consistently.
      const auto& pose = truth.CameraFromBoard(v, i);
      const double direct = (v.pixels[0] - truth.Pixel(capture.board, pose, v.ids[0])).norm();
      const double turned = (v.pixels[0] - truth.Pixel(capture.board, pose, n - 1 - v.ids[0])).norm();
      if (turned < direct) {
        for (int& id : v.ids) id = n - 1 - id;
        std::reverse(v.ids.begin(), v.ids.end());
        std::reverse(v.pixels.begin(), v.pixels.end());
      }
    }
    numbered.push_back(v);
  }
  EXPECT_EQ(positions_found, 3);  // the pole and both 45-degree positions
  const Accuracy a = Measure(capture, numbered);
  EXPECT_GT(a.corners, 200u);
  EXPECT_LT(a.rms, kCornerRms_px);
  EXPECT_LT(a.worst, kCornerWorst_px);
  std::printf("chessboard refined: %zu corners, RMS %.4f px, worst %.3f px\n", a.corners, a.rms, a.worst);
}

// A copy of the ChArUco capture with position `position`'s target frame changed by `edit`.
fs::path EditedCopy(const fs::path& from, const fs::path& to, int position,
                    const std::function<void(cv::Mat& dn16)>& edit) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  const fs::path frame = to / "positions" / ("000" + std::to_string(position)) / "target.png";
  cv::Mat image = cv::imread(frame.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.type(), CV_16U);
  edit(image);
  EXPECT_TRUE(cv::imwrite(frame.string(), image));
  return to;
}

// (One test, as each test process simulates the capture again under CTest.)
TEST_F(DetectCaptureTest, BlurredSaturatedEdgeOnAndWrongSizeFrames) {
  const fs::path source = Simulated(false);
  // Sharpness measured on this frame (unscaled): 8400 sharp, 2000, 1050, 430,
  // 170 after a Gaussian blur of 0.7, 1, 1.5, 2 px; the default rig's frames
  // are all above 4000.
  constexpr double kBlurSigma_px = 2.0;
  // Position 0 is the pole: head-on, sharp and usable as simulated.
  const auto blurred = acquisition::ReadCaptureManifest(EditedCopy(source, dir_ / "blurred", 0, [&](cv::Mat& m) {
    cv::GaussianBlur(m, m, cv::Size(), kBlurSigma_px);
  }));
  auto overexposed = [&](const char* name, double factor) {
    return acquisition::ReadCaptureManifest(EditedCopy(source, dir_ / name, 0, [factor](cv::Mat& m) {
      m.convertTo(m, CV_32F);
      m = cv::min(m * factor, 4095.0 * 16);  // the top code, 4095 << 4
      m.convertTo(m, CV_16U);
    }));
  };
  // Four times the exposure: the white squares clip, the corners (mid-grey) do not.
  const auto clipped_white = overexposed("clipped_white", 4);
  // Twelve times: the corners clip too (mid-grey, about 800 DN as simulated),
  // the black squares (about 130 DN) do not, so the board is still found.
  const auto saturated = overexposed("saturated", 12);
  DetectOptions options;
  const auto sharp = DetectCapture(acquisition::ReadCaptureManifest(source), options);
  const auto b = DetectCapture(blurred, options);
  const auto s = DetectCapture(saturated, options);
  const auto w = DetectCapture(clipped_white, options);
  const size_t pole = 3;
  ASSERT_TRUE(sharp[pole].usable) << sharp[pole].reason;
  EXPECT_EQ(sharp[pole].diagnostics.saturated_fraction, 0.0);
  std::printf("sharpness: sharp %.0f, blurred %.0f; saturated fraction %.3f\n", sharp[pole].diagnostics.sharpness,
              b[pole].diagnostics.sharpness, s[pole].diagnostics.saturated_fraction);
  EXPECT_FALSE(b[pole].usable);
  EXPECT_EQ(b[pole].faults, std::vector<DetectionFault>{DetectionFault::kBlurred}) << b[pole].reason;
  EXPECT_FALSE(s[pole].usable);
  EXPECT_EQ(s[pole].faults, std::vector<DetectionFault>{DetectionFault::kSaturated}) << s[pole].reason;
  EXPECT_GT(s[pole].diagnostics.saturated_corners, 0) << s[pole].reason << " " << s[pole].ids.size();
  // Clipped white squares barely move a corner (a monotone response keeps an
  // ideal corner's point symmetry; lens blur, noise and the markers break it
  // a little): the view is used and its corners move by less than the
  // detector's own error against the truth, 0.051 px RMS on the default rig
  // (kMarkerMarginPx's measurement in detect.cc). Measured: 0.040 px.
  constexpr double kClippedCornerShiftTolerance_px = 0.051;
  ASSERT_TRUE(w[pole].usable) << w[pole].reason;
  EXPECT_GT(w[pole].diagnostics.saturated_fraction, options.max_saturated_fraction);  // of the board: clipped
  EXPECT_EQ(w[pole].diagnostics.saturated_corners, 0);
  double shift2 = 0;
  int common = 0;
  for (size_t i = 0, j = 0; i < sharp[pole].ids.size() && j < w[pole].ids.size();) {
    if (sharp[pole].ids[i] < w[pole].ids[j]) ++i;
    else if (sharp[pole].ids[i] > w[pole].ids[j]) ++j;
    else shift2 += (sharp[pole].pixels[i++] - w[pole].pixels[j++]).squaredNorm(), ++common;
  }
  ASSERT_GT(common, 0.9 * static_cast<double>(sharp[pole].ids.size()));
  const double shift_rms = std::sqrt(shift2 / common);
  std::printf("clipped white squares: %d corners, RMS shift %.4f px\n", common, shift_rms);
  EXPECT_LT(shift_rms, kClippedCornerShiftTolerance_px);
  // The other views are untouched.
  EXPECT_TRUE(b[pole + 1].usable && s[pole + 1].usable && w[pole + 1].usable);
  // Every simulated frame is far sharper than the threshold.
  for (const auto& v : sharp) {
    if (!v.ids.empty()) {
      EXPECT_GT(v.diagnostics.sharpness, 2 * options.min_sharpness) << v.image;
    }
  }

  // Edge-on: the 45-degree positions against a 30-degree limit.
  options.max_board_tilt_deg = 30;
  const auto steep = DetectCapture(acquisition::ReadCaptureManifest(source), options);
  int edge_on = 0;
  for (const auto& v : steep) {
    if (v.kind != ViewKind::kPosition || v.ids.empty()) continue;
    if (v.diagnostics.board_tilt_deg > 30) {
      EXPECT_FALSE(v.usable);
      EXPECT_NE(std::ranges::find(v.faults, DetectionFault::kEdgeOn), v.faults.end()) << v.reason;
      ++edge_on;
    } else {
      EXPECT_TRUE(v.usable) << v.reason;
    }
  }
  EXPECT_EQ(edge_on, 2);

  // A frame of the wrong size is an error naming it, not a rejection.
  const fs::path copy = EditedCopy(Simulated(false), dir_ / "small_frame", 1, [](cv::Mat& m) {
    cv::resize(m, m, cv::Size(320, 240));
  });
  const auto capture = acquisition::ReadCaptureManifest(copy);
  try {
    DetectCapture(capture, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.info().file.find("positions/0001/target.png"), std::string::npos) << e.what();
    EXPECT_NE(e.info().rule.find("320x240"), std::string::npos) << e.what();
    EXPECT_NE(e.info().rule.find("640x480"), std::string::npos) << e.what();
  }
}

// ---- Folders of photos --------------------------------------------------

// A photo of `board`: its reflectance drawn at 40 px per square, seen through
// the homography photo_from_board (board metres to photo pixels), blurred,
// with noise, as grey (or BGR colour).
cv::Mat Photo(const CalibrationBoard& board, const cv::Matx33d& photo_from_board, cv::Size size, uint32_t seed,
              bool colour) {
  constexpr double kDrawnPxPerSquare = 40;
  const double ppm = kDrawnPxPerSquare / board.square_length_m();
  const Eigen::Vector2d lo = board.board_min_m() - Eigen::Vector2d::Constant(board.square_length_m());
  const Eigen::Vector2d hi = board.board_max_m() + Eigen::Vector2d::Constant(board.square_length_m());
  cv::Mat drawn(static_cast<int>((hi.y() - lo.y()) * ppm), static_cast<int>((hi.x() - lo.x()) * ppm), CV_32F);
  for (int y = 0; y < drawn.rows; ++y) {
    for (int x = 0; x < drawn.cols; ++x) {
      // Pixel (x, y)'s centre; mean over 2 x 2 points against aliasing.
      double sum = 0;
      for (double dy : {-0.25, 0.25}) {
        for (double dx : {-0.25, 0.25}) sum += board.Reflectance(lo.x() + (x + 0.5 + dx) / ppm, lo.y() + (y + 0.5 + dy) / ppm);
      }
      drawn.at<float>(y, x) = static_cast<float>(30 + 200 * sum / 4);
    }
  }
  // drawn pixel from board metres: X = (x - lo) * ppm - 0.5 (pixel centres at integers).
  const cv::Matx33d drawn_from_board(ppm, 0, -lo.x() * ppm - 0.5, 0, ppm, -lo.y() * ppm - 0.5, 0, 0, 1);
  cv::Mat photo;
  cv::warpPerspective(drawn, photo, cv::Mat(drawn_from_board * photo_from_board.inv()), size,
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(60));
  cv::GaussianBlur(photo, photo, cv::Size(), 0.7);  // the lens
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, 2.0f);
  for (int y = 0; y < photo.rows; ++y) {
    for (int x = 0; x < photo.cols; ++x) photo.at<float>(y, x) += noise(rng);
  }
  cv::Mat out;
  photo.convertTo(out, CV_8U);
  if (colour) cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  return out;
}

// The board as printed: the same geometry on white paper one square wide,
// on a grey table.
CalibrationBoard Printed(const CalibrationBoard& b) {
  acquisition::BoardAppearance a;
  a.margin_m = b.square_length_m();
  a.outside_reflectance = 0.3;
  return b.type() == acquisition::BoardType::kChessboard
             ? CalibrationBoard::Chessboard(b.inner_corners_x(), b.inner_corners_y(), b.square_length_m(), a)
             : CalibrationBoard::Charuco(b.squares_x(), b.squares_y(), b.square_length_m(), b.marker_length_m(),
                                         b.dictionary(), a);
}

// photo_from_board for a camera (f = 900 px) looking at the board's centre
// from `distance_m`, the board turned by `roll_deg` and tilted by `tilt_deg`.
cv::Matx33d ViewOf(const CalibrationBoard& board, cv::Size size, double distance_m, double tilt_deg, double roll_deg) {
  const Eigen::Vector2d c = board.pattern_center_m();
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(tilt_deg * M_PI / 180, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  const Eigen::Vector3d t = Eigen::Vector3d(0, 0, distance_m) - r * Eigen::Vector3d(c.x(), c.y(), 0);
  const cv::Matx33d k(900, 0, (size.width - 1) / 2.0, 0, 900, (size.height - 1) / 2.0, 0, 0, 1);
  const cv::Matx33d rt(r(0, 0), r(0, 1), t.x(), r(1, 0), r(1, 1), t.y(), r(2, 0), r(2, 1), t.z());
  return k * rt;
}

class DetectFolderTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nfp_detect_folder_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// Printed boards photographed as a user would: 8-bit JPEG (quality 85),
// colour PNG and 16-bit PNG, turned every way; a text file that is skipped.
TEST_F(DetectFolderTest, PhotosOfPrintedBoardsGiveTheTrueCorners) {
  // JPEG blocks and 8-bit quantisation: measured 0.03 to 0.05 px RMS.
  constexpr double kPhotoCornerRms_px = 0.08;
  const cv::Size size(800, 600);
  for (const std::string spec : {"chessboard:9x6:0.03", "charuco:7x5:0.04:0.03:DICT_4X4_50"}) {
    SCOPED_TRACE(spec);
    const CalibrationBoard board = ParseBoardSpec(spec);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    struct Shot {
      const char* name;
      double tilt_deg, roll_deg;
    };
    // 180 degrees of roll: a 9 x 6 chessboard (cols + rows odd) must still number from its black corner.
    const Shot shots[] = {{"a.jpg", 10, 5}, {"b.JPEG", 35, 180}, {"c.png", 25, 95}, {"d.png", 40, -60}};
    std::vector<cv::Matx33d> views;
    for (size_t i = 0; i < std::size(shots); ++i) {
      views.push_back(ViewOf(board, size, board.type() == acquisition::BoardType::kChessboard ? 0.55 : 0.6,
                             shots[i].tilt_deg, shots[i].roll_deg));
      cv::Mat photo = Photo(Printed(board), views.back(), size, static_cast<uint32_t>(i + 1), i == 2);
      const fs::path path = dir_ / shots[i].name;
      if (i == 3) {
        cv::Mat wide;
        photo.convertTo(wide, CV_16U, 257.0);  // a 16-bit PNG
        photo = wide;
      }
      ASSERT_TRUE(cv::imwrite(path.string(), photo, {cv::IMWRITE_JPEG_QUALITY, 85}));
    }
    WriteFileAtomic(dir_ / "notes.txt", std::string("not an image\n"));
    const auto found = DetectImageFolder(dir_, board, {});
    ASSERT_EQ(found.size(), 4u);
    ExpectWellFormed(found, board);
    std::vector<Eigen::Vector2d> errors;
    for (size_t i = 0; i < found.size(); ++i) {
      const ViewObservations& v = found[i];
      EXPECT_EQ(v.image, shots[i].name);  // sorted by name
      EXPECT_EQ(v.kind, ViewKind::kIntrinsics);
      EXPECT_TRUE(v.usable) << v.image << ": " << v.reason;
      EXPECT_EQ(v.width_px, 800);
      EXPECT_GT(v.diagnostics.corners_found, board.corners_in_board().size() * 3 / 4) << v.image;
      EXPECT_NEAR(v.diagnostics.board_tilt_deg, shots[i].tilt_deg, 5.0) << v.image;
      for (size_t k = 0; k < v.ids.size(); ++k) {
        const Eigen::Vector3d& p = board.corners_in_board()[static_cast<size_t>(v.ids[k])];
        const cv::Vec3d q = views[i] * cv::Vec3d(p.x(), p.y(), 1);
        const Eigen::Vector2d e = v.pixels[k] - Eigen::Vector2d(q[0] / q[2], q[1] / q[2]);
        EXPECT_LT(e.norm(), kCornerWorst_px) << v.image << " corner " << v.ids[k];
        errors.push_back(e);
      }
    }
    const double rms = detect_truth::Rms(errors);
    std::printf("%s photos: %zu corners, RMS %.4f px\n", spec.c_str(), errors.size(), rms);
    EXPECT_LT(rms, kPhotoCornerRms_px);
  }
}

TEST_F(DetectFolderTest, EmptyFoldersMixedSizesAndNanPixelsAreErrors) {
  const CalibrationBoard board = ParseBoardSpec("chessboard:9x6:0.03");
  WriteFileAtomic(dir_ / "readme.md", std::string("no images here\n"));
  EXPECT_THROW(DetectImageFolder(dir_, board, {}), Error);
  EXPECT_THROW(DetectImageFolder(dir_ / "missing", board, {}), Error);

  ASSERT_TRUE(cv::imwrite((dir_ / "a.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(100))));
  ASSERT_TRUE(cv::imwrite((dir_ / "b.png").string(), cv::Mat(600, 800, CV_8U, cv::Scalar(100))));
  try {
    DetectImageFolder(dir_, board, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.info().file.find("b.png"), std::string::npos) << e.what();
  }
  fs::remove(dir_ / "b.png");
  // A blank image is no error: it is reported, not used.
  const auto blank = DetectImageFolder(dir_, board, {});
  ASSERT_EQ(blank.size(), 1u);
  EXPECT_FALSE(blank[0].usable);
  EXPECT_EQ(blank[0].reason, "board not found");

  cv::Mat floats(480, 640, CV_32F, cv::Scalar(0.5f));
  floats.at<float>(17, 42) = std::numeric_limits<float>::quiet_NaN();
  ASSERT_TRUE(cv::imwrite((dir_ / "c.tiff").string(), floats));
  try {
    DetectImageFolder(dir_, board, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.info().file.find("c.tiff"), std::string::npos) << e.what();
    EXPECT_NE(e.info().rule.find("(42, 17) is NaN"), std::string::npos) << e.what();
  }
}

TEST(ParseBoardSpec, ReadsBothBoardTypes) {
  const CalibrationBoard chess = ParseBoardSpec("chessboard:9x6:0.025");
  EXPECT_EQ(chess.type(), acquisition::BoardType::kChessboard);
  EXPECT_EQ(chess.inner_corners_x(), 9);
  EXPECT_EQ(chess.inner_corners_y(), 6);
  EXPECT_EQ(chess.square_length_m(), 0.025);
  const CalibrationBoard charuco = ParseBoardSpec("charuco:10x8:0.05:0.0375:DICT_5X5_100");
  EXPECT_EQ(charuco.type(), acquisition::BoardType::kCharuco);
  EXPECT_EQ(charuco.squares_x(), 10);
  EXPECT_EQ(charuco.squares_y(), 8);
  EXPECT_EQ(charuco.marker_length_m(), 0.0375);
  EXPECT_EQ(charuco.dictionary(), "DICT_5X5_100");
}

TEST(ParseBoardSpec, ErrorsNameTheBadPart) {
  const std::pair<const char*, const char*> cases[] = {
      {"chess:9x6:0.025", "chess"},
      {"chessboard:9x6", "chessboard:9x6"},
      {"chessboard:9by6:0.025", "9by6"},
      {"chessboard:9x1:0.025", "1"},
      {"chessboard:9x6:-0.025", "-0.025"},
      {"chessboard:9x6:0.025m", "0.025m"},
      {"chessboard:9x6:nan", "nan"},
      {"charuco:10x8:0.05:0.0375", "charuco:10x8:0.05:0.0375"},
      {"charuco:10x8:0.05:0.06:DICT_5X5_100", "0.06"},
      {"charuco:10x8:0.05:0.0375:DICT_5X5_999", "DICT_5X5_999"},
  };
  for (const auto& [spec, part] : cases) {
    try {
      ParseBoardSpec(spec);
      ADD_FAILURE() << spec << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.info().value, part) << spec << ": " << e.what();
    }
  }
  // Valid parts, but more markers than the dictionary holds: the board's own error.
  EXPECT_THROW(ParseBoardSpec("charuco:20x20:0.04:0.03:DICT_5X5_50"), Error);
}

TEST(DetectOptions, ValidateNamesTheField) {
  const std::pair<const char*, std::function<void(DetectOptions&)>> cases[] = {
      {"min_corners", [](DetectOptions& o) { o.min_corners = 3; }},
      {"min_sharpness", [](DetectOptions& o) { o.min_sharpness = std::nan(""); }},
      {"max_saturated_fraction", [](DetectOptions& o) { o.max_saturated_fraction = 1.5; }},
      {"max_board_tilt_deg", [](DetectOptions& o) { o.max_board_tilt_deg = 0; }},
      {"threads", [](DetectOptions& o) { o.threads = -1; }},
  };
  DetectOptions{}.Validate();
  for (const auto& [field, change] : cases) {
    DetectOptions o;
    change(o);
    try {
      o.Validate();
      ADD_FAILURE() << field << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.info().field, field);
    }
  }
}

}  // namespace
}  // namespace nfp::calibration
