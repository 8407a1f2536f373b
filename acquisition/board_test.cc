#include "nfp/acquisition/board.h"

#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// OpenCV stores board geometry as float: relative precision 2^-24, a few ulps on
// coordinates of order a board's size (< 1 m).
constexpr double kFloatGeometryTolerance_m = 1e-6;  // worst case
// Target of the issue for corners found in rendered frames; worst case over corners.
constexpr double kCornerTolerance_px = 0.05;

struct CharucoCase {
  int squares_x, squares_y;
  double square_m, marker_m;
  const char* dictionary;
};

class CharucoVsOpenCV : public ::testing::TestWithParam<CharucoCase> {};

TEST_P(CharucoVsOpenCV, CornersMarkersAndBitsMatchOpenCV) {
  const CharucoCase c = GetParam();
  const auto board = CalibrationBoard::Charuco(c.squares_x, c.squares_y, c.square_m, c.marker_m, c.dictionary);
  const auto& names = ArucoDictionaryNames();
  const int dict_id = static_cast<int>(std::find(names.begin(), names.end(), c.dictionary) - names.begin());
  const auto dict = cv::aruco::getPredefinedDictionary(dict_id);
  const auto cv_board = cv::aruco::CharucoBoard::create(c.squares_x, c.squares_y, static_cast<float>(c.square_m),
                                                        static_cast<float>(c.marker_m), dict);

  ASSERT_EQ(board.corners_in_board().size(), cv_board->chessboardCorners.size());
  for (size_t k = 0; k < board.corners_in_board().size(); ++k) {
    const cv::Point3f& p = cv_board->chessboardCorners[k];
    EXPECT_NEAR(board.corners_in_board()[k].x(), p.x, kFloatGeometryTolerance_m) << "corner " << k;
    EXPECT_NEAR(board.corners_in_board()[k].y(), p.y, kFloatGeometryTolerance_m) << "corner " << k;
    EXPECT_EQ(board.corners_in_board()[k].z(), 0.0);
  }
  ASSERT_EQ(board.markers().size(), cv_board->ids.size());
  for (size_t m = 0; m < board.markers().size(); ++m) {
    const BoardMarker& marker = board.markers()[m];
    EXPECT_EQ(marker.id, cv_board->ids[m]);
    for (int k = 0; k < 4; ++k) {
      const cv::Point3f& p = cv_board->objPoints[m][static_cast<size_t>(k)];
      EXPECT_NEAR(marker.corners_in_board[static_cast<size_t>(k)].x(), p.x, kFloatGeometryTolerance_m);
      EXPECT_NEAR(marker.corners_in_board[static_cast<size_t>(k)].y(), p.y, kFloatGeometryTolerance_m);
    }
    // Bits against OpenCV's own drawing of the marker (one pixel per module).
    cv::Mat drawn;
    dict->drawMarker(marker.id, marker.bits_per_side + 2, drawn, 1);
    for (int r = 0; r < marker.bits_per_side; ++r) {
      for (int col = 0; col < marker.bits_per_side; ++col) {
        EXPECT_EQ(marker.bits[static_cast<size_t>(r * marker.bits_per_side + col)] != 0,
                  drawn.at<uint8_t>(r + 1, col + 1) > 127)
            << "marker " << marker.id << " bit " << r << "," << col;
      }
    }
  }
}

// Reflectance sampled at the centre of every square, marker module and margin
// cell against cv::aruco::CharucoBoard::draw.
TEST_P(CharucoVsOpenCV, ReflectanceMatchesDrawModuleByModule) {
  const CharucoCase c = GetParam();
  BoardAppearance appearance;
  appearance.margin_m = c.square_m;
  const auto board =
      CalibrationBoard::Charuco(c.squares_x, c.squares_y, c.square_m, c.marker_m, c.dictionary, appearance);
  const auto& names = ArucoDictionaryNames();
  const int dict_id = static_cast<int>(std::find(names.begin(), names.end(), c.dictionary) - names.begin());
  const auto cv_board = cv::aruco::CharucoBoard::create(c.squares_x, c.squares_y, static_cast<float>(c.square_m),
                                                        static_cast<float>(c.marker_m),
                                                        cv::aruco::getPredefinedDictionary(dict_id));
  constexpr int kPixelsPerSquare = 160;  // modules of >= 10 px: centres are far from any edge
  const int margin_px = kPixelsPerSquare;
  cv::Mat image;
  cv_board->draw(cv::Size(c.squares_x * kPixelsPerSquare + 2 * margin_px, c.squares_y * kPixelsPerSquare + 2 * margin_px),
                 image, margin_px, 1);
  auto drawn_white = [&](double x_m, double y_m) {
    const int u = static_cast<int>(std::floor(margin_px + x_m / c.square_m * kPixelsPerSquare));
    const int v = static_cast<int>(std::floor(margin_px + y_m / c.square_m * kPixelsPerSquare));
    return image.at<uint8_t>(v, u) > 127;
  };
  auto ours_white = [&](double x_m, double y_m) { return board.Reflectance(x_m, y_m) > 0.5; };
  int checked = 0;
  // Square centres, and the margin ring of cells around the pattern.
  for (int j = -1; j <= c.squares_y; ++j) {
    for (int i = -1; i <= c.squares_x; ++i) {
      const double x = (i + 0.5) * c.square_m, y = (j + 0.5) * c.square_m;
      const bool inside = i >= 0 && j >= 0 && i < c.squares_x && j < c.squares_y;
      if (inside && (i + j) % 2 == 1) continue;  // a marker square: its modules are checked below
      EXPECT_EQ(ours_white(x, y), drawn_white(x, y)) << "square " << i << "," << j;
      ++checked;
    }
  }
  for (const BoardMarker& m : board.markers()) {
    const int n = m.bits_per_side + 2;
    const double module = c.marker_m / n;
    for (int r = 0; r < n; ++r) {
      for (int col = 0; col < n; ++col) {
        const double x = m.corners_in_board[0].x() + (col + 0.5) * module;
        const double y = m.corners_in_board[0].y() + (r + 0.5) * module;
        EXPECT_EQ(ours_white(x, y), drawn_white(x, y)) << "marker " << m.id << " module " << r << "," << col;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, c.squares_x * c.squares_y);
  // Outside the margin: the outside reflectance.
  EXPECT_EQ(board.Reflectance(-c.square_m - 1e-9, 0.01), appearance.outside_reflectance);
  EXPECT_EQ(board.Reflectance(0.01, (c.squares_y + 1) * c.square_m + 1e-9), appearance.outside_reflectance);
}

INSTANTIATE_TEST_SUITE_P(Boards, CharucoVsOpenCV,
                         ::testing::Values(CharucoCase{5, 4, 0.04, 0.03, "DICT_5X5_100"},
                                           CharucoCase{10, 8, 0.05, 0.0375, "DICT_5X5_100"},
                                           CharucoCase{7, 7, 0.03, 0.02, "DICT_4X4_50"},
                                           CharucoCase{6, 9, 0.02, 0.015, "DICT_6X6_250"}),
                         [](const auto& p) {
                           return std::to_string(p.param.squares_x) + "x" + std::to_string(p.param.squares_y) +
                                  "_" + p.param.dictionary;
                         });

// Exact area averages: additivity over a split (exact up to rounding) and a
// brute-force midpoint integration of Reflectance.
TEST(BoardCoverage, MeanReflectanceIsExactAreaAverage) {
  BoardAppearance a;
  a.margin_m = 0.01;
  a.outside_reflectance = 0.3;
  const auto board = CalibrationBoard::Charuco(5, 4, 0.04, 0.03, "DICT_5X5_100", a);
  // Rounding only: sums of O(100) products of lengths ~ 0.01 m.
  constexpr double kAdditivityTolerance = 1e-12;
  const double rects[][4] = {{-0.02, -0.02, 0.21, 0.17}, {0.041, 0.003, 0.079, 0.038}, {0.1234, 0.0567, 0.1291, 0.0611}};
  for (const auto& r : rects) {
    const double xm = 0.37 * r[0] + 0.63 * r[2];
    const double whole = board.MeanReflectance(r[0], r[1], r[2], r[3]);
    const double left = board.MeanReflectance(r[0], r[1], xm, r[3]);
    const double right = board.MeanReflectance(xm, r[1], r[2], r[3]);
    EXPECT_NEAR(whole, 0.63 * left + 0.37 * right, kAdditivityTolerance);  // left holds 63 % of the area
    // Midpoint rule on an n x n grid: error bounded by the edge cells' share,
    // about (edge length / cell) / n^2; 1000^2 samples over a few dozen edges.
    constexpr int kSamples = 1000;
    constexpr double kMidpointTolerance = 5e-3;
    double sum = 0;
    for (int j = 0; j < kSamples; ++j) {
      for (int i = 0; i < kSamples; ++i) {
        sum += board.Reflectance(r[0] + (i + 0.5) / kSamples * (r[2] - r[0]), r[1] + (j + 0.5) / kSamples * (r[3] - r[1]));
      }
    }
    EXPECT_NEAR(whole, sum / (kSamples * kSamples), kMidpointTolerance);
  }
  // A black square is black; a square with a marker has the marker's black share.
  EXPECT_DOUBLE_EQ(board.MeanReflectance(0.0, 0.0, 0.04, 0.04), a.black_reflectance);
  const BoardMarker& m = board.markers()[0];
  int black_modules = 4 * (m.bits_per_side + 1);
  for (uint8_t b : m.bits) black_modules += b == 0;
  const double n2 = (m.bits_per_side + 2) * (m.bits_per_side + 2);
  const double black_share = black_modules / n2 * (0.03 * 0.03) / (0.04 * 0.04);
  EXPECT_NEAR(board.MeanReflectance(0.04, 0.0, 0.08, 0.04),
              black_share * a.black_reflectance + (1 - black_share) * a.white_reflectance, kAdditivityTolerance);
}

// An axis-aligned orthographic image with exact area coverage per pixel;
// OpenCV's pixel convention (integer coordinates at pixel centres).
cv::Mat RenderOrthographic(const CalibrationBoard& board, double pixels_per_m, const Eigen::Vector2d& origin_px,
                           int width, int height) {
  cv::Mat image(height, width, CV_8U);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const double x0 = (u - 0.5 - origin_px.x()) / pixels_per_m, x1 = (u + 0.5 - origin_px.x()) / pixels_per_m;
      const double y0 = (v - 0.5 - origin_px.y()) / pixels_per_m, y1 = (v + 0.5 - origin_px.y()) / pixels_per_m;
      image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(255.0 * board.MeanReflectance(x0, y0, x1, y1));
    }
  }
  return image;
}

TEST(Chessboard, ObjectPointsInOpenCVOrder) {
  const auto board = CalibrationBoard::Chessboard(9, 6, 0.025);
  ASSERT_EQ(board.corners_in_board().size(), 54u);
  EXPECT_EQ(board.corners_in_board()[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(board.corners_in_board()[1], Eigen::Vector3d(0.025, 0, 0));
  EXPECT_EQ(board.corners_in_board()[9], Eigen::Vector3d(0, 0.025, 0));
  EXPECT_EQ(board.Reflectance(-0.01, -0.01), board.appearance().black_reflectance);
  EXPECT_EQ(board.Reflectance(0.01, -0.01), board.appearance().white_reflectance);
}

// findChessboardCornersSB (CALIB_CB_ACCURACY) on exact renders. Its own error
// depends on the scale, with a sign that changes with it (measured on OpenCV
// 4.6: worst 0.09 px at 23 px per square, 0.03 px at 31 to 52), while the mean
// error of the classic detector + cornerSubPix stays below 0.01 px at every
// scale, so the renders carry no offset; this test uses scales where SB meets
// the 0.05 px.
class ChessboardDetection : public ::testing::TestWithParam<double> {};

TEST_P(ChessboardDetection, FindChessboardCornersSBFindsTheTrueCorners) {
  BoardAppearance a;
  a.margin_m = 0.025;
  const auto board = CalibrationBoard::Chessboard(9, 6, 0.025, a);
  const double pixels_per_m = GetParam() / 0.025;  // non-integer: corners fall anywhere in a pixel
  const Eigen::Vector2d origin_px(61.3, 57.8);
  const int width = static_cast<int>(origin_px.x() + pixels_per_m * 0.26) + 40;
  const int height = static_cast<int>(origin_px.y() + pixels_per_m * 0.18) + 40;
  const cv::Mat image = RenderOrthographic(board, pixels_per_m, origin_px, width, height);
  std::vector<cv::Point2f> found;
  ASSERT_TRUE(cv::findChessboardCornersSB(image, cv::Size(9, 6), found,
                                          cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY));
  ASSERT_EQ(found.size(), 54u);
  // The detector may number the corners from either end of the board.
  double forward = 0, reverse = 0;
  for (size_t k = 0; k < found.size(); ++k) {
    const Eigen::Vector3d& p = board.corners_in_board()[k];
    const Eigen::Vector2d expected = origin_px + pixels_per_m * p.head<2>();
    const cv::Point2f& f = found[k];
    const cv::Point2f& r = found[found.size() - 1 - k];
    forward = std::max(forward, std::hypot(f.x - expected.x(), f.y - expected.y()));
    reverse = std::max(reverse, std::hypot(r.x - expected.x(), r.y - expected.y()));
  }
  EXPECT_LT(std::min(forward, reverse), kCornerTolerance_px) << "forward " << forward << " reverse " << reverse;
}

INSTANTIATE_TEST_SUITE_P(PixelsPerSquare, ChessboardDetection, ::testing::Values(31.11, 41.7, 52.3),
                         [](const auto& p) { return "px" + std::to_string(static_cast<int>(p.param * 100)); });

// OpenCV's ArUco detector on an exact render of a ChArUco board: every marker
// decoded with the id and place this board gives it, every ChArUco corner
// interpolated with its id. OpenCV 4.6's interpolateCornersCharuco returns the
// corners offset by about +0.5 px in x and y (a bias OpenCV users report; the
// chessboard test above shows the renders carry none). The test pins that
// offset: if it fails after an OpenCV upgrade, the bias is gone and the
// tolerance here should become kCornerTolerance_px.
TEST(CharucoDetection, OpenCVDecodesEveryMarkerAndCorner) {
  BoardAppearance a;
  a.margin_m = 0.05;
  const auto board = CalibrationBoard::Charuco(10, 8, 0.05, 0.0375, "DICT_5X5_100", a);
  const auto cv_board = cv::aruco::CharucoBoard::create(10, 8, 0.05f, 0.0375f,
                                                        cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100));
  const double pixels_per_m = 61.7 / 0.05;
  const Eigen::Vector2d origin_px(77.3, 76.6);
  const cv::Mat image = RenderOrthographic(board, pixels_per_m, origin_px, static_cast<int>(77.3 + pixels_per_m * 0.55),
                                           static_cast<int>(76.6 + pixels_per_m * 0.45));
  auto to_px = [&](const Eigen::Vector3d& p) -> Eigen::Vector2d { return origin_px + pixels_per_m * p.head<2>(); };
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(image, cv_board->dictionary, marker_corners, ids);
  ASSERT_EQ(ids.size(), board.markers().size());
  // detectMarkers' corners, unrefined, are good to about a pixel and a half.
  constexpr double kMarkerCornerTolerance_px = 2.0;  // worst case
  for (size_t i = 0; i < ids.size(); ++i) {
    ASSERT_GE(ids[i], 0);
    ASSERT_LT(ids[i], static_cast<int>(board.markers().size()));
    for (size_t c = 0; c < 4; ++c) {
      const Eigen::Vector2d expected = to_px(board.markers()[static_cast<size_t>(ids[i])].corners_in_board[c]);
      EXPECT_LT(std::hypot(marker_corners[i][c].x - expected.x(), marker_corners[i][c].y - expected.y()),
                kMarkerCornerTolerance_px)
          << "marker " << ids[i] << " corner " << c;
    }
  }
  std::vector<cv::Point2f> corners;
  std::vector<int> corner_ids;
  const int n = cv::aruco::interpolateCornersCharuco(marker_corners, ids, image, cv_board, corners, corner_ids);
  ASSERT_EQ(n, static_cast<int>(board.corners_in_board().size()));
  constexpr double kOpenCV46Bias_px = 0.5;
  constexpr double kBiasTolerance_px = 0.1;       // mean over 63 corners
  constexpr double kResidualTolerance_px = 0.45;  // worst case, after the bias
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> errors;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d expected = to_px(board.corners_in_board()[static_cast<size_t>(corner_ids[static_cast<size_t>(k)])]);
    errors.emplace_back(corners[static_cast<size_t>(k)].x - expected.x(), corners[static_cast<size_t>(k)].y - expected.y());
    mean += errors.back() / n;
  }
  EXPECT_NEAR(mean.x(), kOpenCV46Bias_px, kBiasTolerance_px);
  EXPECT_NEAR(mean.y(), kOpenCV46Bias_px, kBiasTolerance_px);
  for (const auto& e : errors) EXPECT_LT((e - Eigen::Vector2d::Constant(kOpenCV46Bias_px)).norm(), kResidualTolerance_px);
}

TEST(BoardErrors, BadGeometryIsAnError) {
  EXPECT_THROW(CalibrationBoard::Chessboard(1, 6, 0.025), Error);
  EXPECT_THROW(CalibrationBoard::Chessboard(9, 6, -0.025), Error);
  EXPECT_THROW(CalibrationBoard::Chessboard(9, 6, std::nan("")), Error);
  EXPECT_THROW(CalibrationBoard::Charuco(5, 4, 0.04, 0.04, "DICT_5X5_100"), Error);
  EXPECT_THROW(CalibrationBoard::Charuco(5, 4, 0.04, 0.03, "DICT_5X5_101"), Error);
  EXPECT_THROW(CalibrationBoard::Charuco(20, 20, 0.04, 0.03, "DICT_5X5_50"), Error);  // 200 markers
  BoardAppearance a;
  a.white_reflectance = 1.5;
  EXPECT_THROW(CalibrationBoard::Chessboard(9, 6, 0.025, a), Error);
}

}  // namespace
}  // namespace nfp::acquisition
