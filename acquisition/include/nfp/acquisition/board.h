// Calibration boards: OpenCV's chessboard and ChArUco targets, as geometry
// (corner and marker positions, exactly as OpenCV defines them) and as an
// exact reflectance map for the renderer.
//
// Board frame (both types): x along the columns (to the right on OpenCV's
// drawn image), y along the rows (down on the drawn image), z = x cross y,
// which points into the board; the printed face is the z = 0 plane and it
// faces -z. A camera looking at the printed face head-on therefore sees the
// board frame's axes aligned with its own (x right, y down, z forward).
//
// Chessboard (inner corners `cols x rows`, square `s`): the origin is the
// first inner corner. Object points are in the order calibrateCamera expects
// for findChessboardCorners output: row-major, point k = (k % cols) * s,
// (k / cols) * s, 0. The squares cover x in [-s, cols * s], y in [-s, rows * s]
// ((cols + 1) x (rows + 1) squares); the corner square at (-s, -s) is black.
//
// ChArUco (cv::aruco::CharucoBoard::create(squares_x, squares_y, s, m, dict),
// OpenCV 4.6): the origin is the board's outer corner; square (i, j) (column
// i, row j) covers [i s, (i + 1) s] x [j s, (j + 1) s] and is black when i + j
// is even, so square (0, 0) is black. Markers sit centred in the white squares,
// ids 0, 1, ... in row-major order of those squares; a marker's corners are
// top-left, top-right, bottom-right, bottom-left in the board frame (as
// CharucoBoard::objPoints). Chessboard corner k is inner corner (k % (sx - 1) +
// 1, k / (sx - 1) + 1) times s, with id k (as CharucoBoard::chessboardCorners).
// A marker has (bits + 2)^2 modules of side m / (bits + 2): a one-module black
// border and the dictionary's bits, row r / column c of bits at module (r + 1,
// c + 1) counted from the marker's top-left corner, 1 = white.
//
// Both types carry a white margin of `margin_m` around the squares; outside
// the margin the reflectance is `outside_reflectance` (default 0: the board
// ends and nothing is there).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace nfp::acquisition {

enum class BoardType { kChessboard, kCharuco };

// What a board looks like to the renderer: diffuse reflectances in [0, 1].
struct BoardAppearance {
  double white_reflectance = 0.85;
  double black_reflectance = 0.04;
  double outside_reflectance = 0.0;
  double margin_m = 0.0;  // white border around the squares
};

struct BoardMarker {
  int id = 0;
  std::array<Eigen::Vector3d, 4> corners_in_board;  // TL, TR, BR, BL (OpenCV order)
  int bits_per_side = 0;
  std::vector<uint8_t> bits;  // row-major, bits_per_side^2, 1 = white, border excluded
};

class CalibrationBoard {
 public:
  // Throws nfp::Error for sizes below 2 inner corners per side, non-positive
  // or non-finite lengths, reflectances outside [0, 1], a negative margin.
  static CalibrationBoard Chessboard(int inner_corners_x, int inner_corners_y, double square_length_m,
                                     const BoardAppearance& appearance = {});
  // Also throws for marker_length_m >= square_length_m, an unknown dictionary
  // name (OpenCV's names: "DICT_5X5_100", "DICT_ARUCO_ORIGINAL", ...), or a
  // board needing more markers than the dictionary holds.
  static CalibrationBoard Charuco(int squares_x, int squares_y, double square_length_m,
                                  double marker_length_m, const std::string& dictionary,
                                  const BoardAppearance& appearance = {});

  BoardType type() const { return type_; }
  int squares_x() const { return squares_x_; }
  int squares_y() const { return squares_y_; }
  // Inner corners per row and per column (cv::Size(cols, rows) for findChessboardCorners).
  int inner_corners_x() const { return squares_x_ - 1; }
  int inner_corners_y() const { return squares_y_ - 1; }
  double square_length_m() const { return square_length_m_; }
  double marker_length_m() const { return marker_length_m_; }
  const std::string& dictionary() const { return dictionary_; }
  const BoardAppearance& appearance() const { return appearance_; }

  // Inner chessboard corners in OpenCV's order; their ids are their indices.
  const std::vector<Eigen::Vector3d>& corners_in_board() const { return corners_; }
  const std::vector<BoardMarker>& markers() const { return markers_; }  // empty for a chessboard

  // The squares' extent, and the board's including the margin (board frame, metres).
  Eigen::Vector2d pattern_min_m() const { return {x_min_, y_min_}; }
  Eigen::Vector2d pattern_max_m() const;
  Eigen::Vector2d board_min_m() const;
  Eigen::Vector2d board_max_m() const;
  Eigen::Vector2d pattern_center_m() const { return 0.5 * (pattern_min_m() + pattern_max_m()); }

  // Reflectance at a point of the board plane (board frame, metres). Exact:
  // squares and modules are half-open boxes [lo, hi).
  double Reflectance(double x_m, double y_m) const;
  // Exact mean reflectance over the box [x0, x1] x [y0, y1] (area-weighted;
  // for analytic antialiasing). Requires x0 < x1 and y0 < y1 (NFP_CHECK).
  double MeanReflectance(double x0_m, double y0_m, double x1_m, double y1_m) const;

 private:
  CalibrationBoard() = default;
  // Area of the black squares and black marker modules inside the box.
  double BlackArea(double x0, double y0, double x1, double y1) const;
  const BoardMarker* MarkerOfSquare(int i, int j) const;

  BoardType type_ = BoardType::kChessboard;
  int squares_x_ = 0, squares_y_ = 0;
  double square_length_m_ = 0, marker_length_m_ = 0;
  std::string dictionary_;
  BoardAppearance appearance_;
  double x_min_ = 0, y_min_ = 0;
  std::vector<Eigen::Vector3d> corners_;
  std::vector<BoardMarker> markers_;
  std::vector<int> marker_of_square_;  // row-major over squares, -1 when none
};

// OpenCV's predefined dictionary names, in cv::aruco::PREDEFINED_DICTIONARY_NAME order.
const std::vector<std::string>& ArucoDictionaryNames();

}  // namespace nfp::acquisition
