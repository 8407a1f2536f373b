#include "nfp/acquisition/board.h"

#include <opencv2/aruco/dictionary.hpp>

#include <algorithm>
#include <cmath>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& value, const std::string& rule) {
  ErrorInfo info;
  info.section = "board";
  info.field = field;
  info.value = value;
  info.rule = rule;
  throw Error(info);
}

void CheckLength(const std::string& field, double v) {
  if (!std::isfinite(v) || v <= 0) Fail(field, std::to_string(v), "must be a finite positive length");
}

void CheckAppearance(const BoardAppearance& a) {
  const std::pair<const char*, double> reflectances[] = {{"white_reflectance", a.white_reflectance},
                                                         {"black_reflectance", a.black_reflectance},
                                                         {"outside_reflectance", a.outside_reflectance}};
  for (const auto& [name, v] : reflectances) {
    if (!(v >= 0 && v <= 1)) Fail(name, std::to_string(v), "must be in [0, 1]");
  }
  if (!std::isfinite(a.margin_m) || a.margin_m < 0) Fail("margin_m", std::to_string(a.margin_m), "must be >= 0");
}

// Overlap length of [a0, a1] and [b0, b1].
double Overlap(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

// Index range [lo, hi] of cells of size `step` starting at `origin` (n cells)
// touched by [x0, x1]; empty when lo > hi.
std::pair<int, int> CellRange(double x0, double x1, double origin, double step, int n) {
  const double a = std::floor((x0 - origin) / step);
  const double b = std::floor((x1 - origin) / step);
  const int lo = static_cast<int>(std::clamp(a, -1.0, static_cast<double>(n)));
  const int hi = static_cast<int>(std::clamp(b, -1.0, static_cast<double>(n)));
  return {std::max(lo, 0), std::min(hi, n - 1)};
}

}  // namespace

const std::vector<std::string>& ArucoDictionaryNames() {
  static const std::vector<std::string> names = {
      "DICT_4X4_50",         "DICT_4X4_100",        "DICT_4X4_250",        "DICT_4X4_1000",
      "DICT_5X5_50",         "DICT_5X5_100",        "DICT_5X5_250",        "DICT_5X5_1000",
      "DICT_6X6_50",         "DICT_6X6_100",        "DICT_6X6_250",        "DICT_6X6_1000",
      "DICT_7X7_50",         "DICT_7X7_100",        "DICT_7X7_250",        "DICT_7X7_1000",
      "DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_16h5",  "DICT_APRILTAG_25h9",  "DICT_APRILTAG_36h10",
      "DICT_APRILTAG_36h11"};
  return names;
}

CalibrationBoard CalibrationBoard::Chessboard(int inner_corners_x, int inner_corners_y, double square_length_m,
                                              const BoardAppearance& appearance) {
  if (inner_corners_x < 2) Fail("inner_corners_x", std::to_string(inner_corners_x), "must be >= 2");
  if (inner_corners_y < 2) Fail("inner_corners_y", std::to_string(inner_corners_y), "must be >= 2");
  CheckLength("square_length_m", square_length_m);
  CheckAppearance(appearance);
  CalibrationBoard b;
  b.type_ = BoardType::kChessboard;
  b.squares_x_ = inner_corners_x + 1;
  b.squares_y_ = inner_corners_y + 1;
  b.square_length_m_ = square_length_m;
  b.appearance_ = appearance;
  b.x_min_ = -square_length_m;
  b.y_min_ = -square_length_m;
  for (int r = 0; r < inner_corners_y; ++r) {
    for (int c = 0; c < inner_corners_x; ++c) b.corners_.emplace_back(c * square_length_m, r * square_length_m, 0.0);
  }
  b.marker_of_square_.assign(static_cast<size_t>(b.squares_x_ * b.squares_y_), -1);
  return b;
}

CalibrationBoard CalibrationBoard::Charuco(int squares_x, int squares_y, double square_length_m,
                                           double marker_length_m, const std::string& dictionary,
                                           const BoardAppearance& appearance) {
  if (squares_x < 2) Fail("squares_x", std::to_string(squares_x), "must be >= 2");
  if (squares_y < 2) Fail("squares_y", std::to_string(squares_y), "must be >= 2");
  CheckLength("square_length_m", square_length_m);
  CheckLength("marker_length_m", marker_length_m);
  if (marker_length_m >= square_length_m) {
    Fail("marker_length_m", std::to_string(marker_length_m), "must be less than square_length_m");
  }
  CheckAppearance(appearance);
  const auto& names = ArucoDictionaryNames();
  const auto it = std::find(names.begin(), names.end(), dictionary);
  if (it == names.end()) Fail("dictionary", dictionary, "must be one of OpenCV's predefined names, e.g. DICT_5X5_100");
  const auto dict = cv::aruco::getPredefinedDictionary(static_cast<int>(it - names.begin()));

  CalibrationBoard b;
  b.type_ = BoardType::kCharuco;
  b.squares_x_ = squares_x;
  b.squares_y_ = squares_y;
  b.square_length_m_ = square_length_m;
  b.marker_length_m_ = marker_length_m;
  b.dictionary_ = dictionary;
  b.appearance_ = appearance;
  b.marker_of_square_.assign(static_cast<size_t>(squares_x * squares_y), -1);
  const int white_squares = squares_x * squares_y / 2;
  if (white_squares > dict->bytesList.rows) {
    Fail("dictionary", dictionary,
         "holds " + std::to_string(dict->bytesList.rows) + " markers; the board needs " + std::to_string(white_squares));
  }
  const double inset = (square_length_m - marker_length_m) / 2;
  for (int j = 0; j < squares_y; ++j) {
    for (int i = 0; i < squares_x; ++i) {
      if ((i + j) % 2 == 0) continue;  // black square
      BoardMarker m;
      m.id = static_cast<int>(b.markers_.size());
      const double x0 = i * square_length_m + inset, y0 = j * square_length_m + inset;
      m.corners_in_board = {Eigen::Vector3d(x0, y0, 0), Eigen::Vector3d(x0 + marker_length_m, y0, 0),
                            Eigen::Vector3d(x0 + marker_length_m, y0 + marker_length_m, 0),
                            Eigen::Vector3d(x0, y0 + marker_length_m, 0)};
      m.bits_per_side = dict->markerSize;
      const cv::Mat bits = cv::aruco::Dictionary::getBitsFromByteList(dict->bytesList.rowRange(m.id, m.id + 1),
                                                                       dict->markerSize);
      for (int r = 0; r < bits.rows; ++r) {
        for (int c = 0; c < bits.cols; ++c) m.bits.push_back(bits.at<uint8_t>(r, c) ? 1 : 0);
      }
      b.marker_of_square_[static_cast<size_t>(j * squares_x + i)] = m.id;
      b.markers_.push_back(std::move(m));
    }
  }
  for (int r = 1; r < squares_y; ++r) {
    for (int c = 1; c < squares_x; ++c) b.corners_.emplace_back(c * square_length_m, r * square_length_m, 0.0);
  }
  return b;
}

Eigen::Vector2d CalibrationBoard::pattern_max_m() const {
  return {x_min_ + squares_x_ * square_length_m_, y_min_ + squares_y_ * square_length_m_};
}
Eigen::Vector2d CalibrationBoard::board_min_m() const {
  return pattern_min_m() - Eigen::Vector2d::Constant(appearance_.margin_m);
}
Eigen::Vector2d CalibrationBoard::board_max_m() const {
  return pattern_max_m() + Eigen::Vector2d::Constant(appearance_.margin_m);
}

const BoardMarker* CalibrationBoard::MarkerOfSquare(int i, int j) const {
  const int m = marker_of_square_[static_cast<size_t>(j * squares_x_ + i)];
  return m < 0 ? nullptr : &markers_[static_cast<size_t>(m)];
}

double CalibrationBoard::BlackArea(double x0, double y0, double x1, double y1) const {
  const double s = square_length_m_;
  const auto [i0, i1] = CellRange(x0, x1, x_min_, s, squares_x_);
  const auto [j0, j1] = CellRange(y0, y1, y_min_, s, squares_y_);
  double area = 0;
  for (int j = j0; j <= j1; ++j) {
    const double sy0 = y_min_ + j * s;
    const double oy = Overlap(y0, y1, sy0, sy0 + s);
    for (int i = i0; i <= i1; ++i) {
      const double sx0 = x_min_ + i * s;
      if ((i + j) % 2 == 0) {
        area += Overlap(x0, x1, sx0, sx0 + s) * oy;
        continue;
      }
      const BoardMarker* m = MarkerOfSquare(i, j);
      if (!m) continue;
      const int n = m->bits_per_side + 2;
      const double module = marker_length_m_ / n;
      const double mx0 = m->corners_in_board[0].x(), my0 = m->corners_in_board[0].y();
      const auto [c0, c1] = CellRange(x0, x1, mx0, module, n);
      const auto [r0, r1] = CellRange(y0, y1, my0, module, n);
      for (int r = r0; r <= r1; ++r) {
        const double oyr = Overlap(y0, y1, my0 + r * module, my0 + (r + 1) * module);
        for (int c = c0; c <= c1; ++c) {
          const bool border = r == 0 || c == 0 || r == n - 1 || c == n - 1;
          const bool black =
              border || m->bits[static_cast<size_t>((r - 1) * m->bits_per_side + (c - 1))] == 0;
          if (black) area += Overlap(x0, x1, mx0 + c * module, mx0 + (c + 1) * module) * oyr;
        }
      }
    }
  }
  return area;
}

double CalibrationBoard::Reflectance(double x_m, double y_m) const {
  const Eigen::Vector2d lo = board_min_m(), hi = board_max_m();
  if (!(x_m >= lo.x() && x_m < hi.x() && y_m >= lo.y() && y_m < hi.y())) return appearance_.outside_reflectance;
  const double s = square_length_m_;
  const double fi = std::floor((x_m - x_min_) / s), fj = std::floor((y_m - y_min_) / s);
  if (fi < 0 || fj < 0 || fi >= squares_x_ || fj >= squares_y_) return appearance_.white_reflectance;  // margin
  const int i = static_cast<int>(fi), j = static_cast<int>(fj);
  if ((i + j) % 2 == 0) return appearance_.black_reflectance;
  const BoardMarker* m = MarkerOfSquare(i, j);
  if (!m) return appearance_.white_reflectance;
  const int n = m->bits_per_side + 2;
  const double module = marker_length_m_ / n;
  const double fc = std::floor((x_m - m->corners_in_board[0].x()) / module);
  const double fr = std::floor((y_m - m->corners_in_board[0].y()) / module);
  if (fc < 0 || fr < 0 || fc >= n || fr >= n) return appearance_.white_reflectance;
  const int c = static_cast<int>(fc), r = static_cast<int>(fr);
  if (r == 0 || c == 0 || r == n - 1 || c == n - 1) return appearance_.black_reflectance;
  return m->bits[static_cast<size_t>((r - 1) * m->bits_per_side + (c - 1))] ? appearance_.white_reflectance
                                                                            : appearance_.black_reflectance;
}

double CalibrationBoard::MeanReflectance(double x0_m, double y0_m, double x1_m, double y1_m) const {
  NFP_CHECK_LT(x0_m, x1_m);
  NFP_CHECK_LT(y0_m, y1_m);
  const Eigen::Vector2d lo = board_min_m(), hi = board_max_m();
  const double area = (x1_m - x0_m) * (y1_m - y0_m);
  const double board_area = Overlap(x0_m, x1_m, lo.x(), hi.x()) * Overlap(y0_m, y1_m, lo.y(), hi.y());
  const double black_area = BlackArea(x0_m, y0_m, x1_m, y1_m);
  const auto& a = appearance_;
  return (a.outside_reflectance * (area - board_area) + a.white_reflectance * (board_area - black_area) +
          a.black_reflectance * black_area) /
         area;
}

}  // namespace nfp::acquisition
