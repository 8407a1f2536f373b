#include "nfp/calibration/detect.h"

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <Eigen/Eigenvalues>
#include <atomic>
#include <charconv>
#include <cmath>
#include <exception>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>

#include "nfp/core/error.h"
#include "nfp/core/format.h"
#include "nfp/io/image.h"

namespace nfp::calibration {
namespace {

namespace fs = std::filesystem;
using acquisition::BoardType;
using acquisition::CalibrationBoard;
using acquisition::CameraIntrinsics;
using acquisition::Pose;

// The 8-bit image the detectors see: the frame stretched so that these
// percentiles of its pixels map to 0 and 255. Robust to a few hot or
// saturated pixels and to dark backgrounds, unlike a min-max stretch.
constexpr double kStretchLowPercentile = 0.5;
constexpr double kStretchHighPercentile = 99.5;

// cornerSubPix windows (half-widths) as fractions of the local square size in
// pixels. A chessboard corner's window may reach towards the neighbouring
// corners (no other edge lies within one square); a ChArUco corner's must stay
// inside the gap between the squares' corner and the markers, (s - m) / 2 per
// side, less a pixel and a half for the lens blur and pixel footprint.
constexpr double kChessboardWindowFraction = 0.4;
constexpr double kCharucoGapMarginPx = 1.5;
constexpr int kMinWindowPx = 2;   // cornerSubPix needs a few pixels of gradient
constexpr int kMaxWindowPx = 25;  // beyond this, more pixels add time, not accuracy
// A refinement that moves a corner further than this left the corner's basin
// (a marker edge or the board's rim in the window): the corner is dropped,
// not used unrefined. Detector corners start within about a pixel.
constexpr double kMaxRefineShiftPx = 2.0;
const cv::TermCriteria kSubPixCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4);

[[noreturn]] void FailImage(const std::string& file, const std::string& rule) {
  throw Error({.file = file, .rule = rule});
}

// A frame as detection sees it: grey values (DN, or the file's code values) as
// float, and the code at which the sensor saturates (<= 0: unknown, float data).
struct Frame {
  cv::Mat grey;  // CV_32F
  double top_code = 0;
};

// The largest value a sample can take given which low bits are ever set: a
// 12-bit sensor left-justified in 16-bit PNG saturates at 65520, not 65535.
double TopCodeOfSamples(const cv::Mat& samples, int bits) {
  uint32_t used = 0;
  if (samples.depth() == CV_16U) {
    for (int y = 0; y < samples.rows; ++y) {
      const auto* row = samples.ptr<uint16_t>(y);
      for (int x = 0; x < samples.cols * samples.channels(); ++x) used |= row[x];
    }
  } else {
    for (int y = 0; y < samples.rows; ++y) {
      const auto* row = samples.ptr<uint8_t>(y);
      for (int x = 0; x < samples.cols * samples.channels(); ++x) used |= row[x];
    }
  }
  int shift = 0;
  while (shift < bits - 1 && used != 0 && (used & (1u << shift)) == 0) ++shift;
  return static_cast<double>(((1u << bits) - 1) & ~((1u << shift) - 1));
}

void CheckFinite(const cv::Mat& grey, const std::string& file) {
  for (int y = 0; y < grey.rows; ++y) {
    const float* row = grey.ptr<float>(y);
    for (int x = 0; x < grey.cols; ++x) {
      if (!std::isfinite(row[x])) {
        FailImage(file, "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") is " +
                            (std::isnan(row[x]) ? "NaN" : "Inf") + ": a float image must be finite");
      }
    }
  }
}

// Grey from 1, 3 or 4 channels (OpenCV's BGR order for files it reads).
cv::Mat ToGrey(const cv::Mat& image, const std::string& file) {
  cv::Mat grey;
  if (image.channels() == 1) grey = image;
  else if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else FailImage(file, "has " + std::to_string(image.channels()) + " channels; 1, 3 or 4 are supported");
  return grey;
}

// A capture frame: 16-bit PNG with DN << shift.
Frame LoadCaptureFrame(const acquisition::CaptureFrame& frame, const acquisition::CaptureManifest& capture) {
  const io::Png16 png = io::ReadPng16(frame.path);
  const CameraIntrinsics& camera = capture.nominal_camera;
  if (png.width != camera.width_px || png.height != camera.height_px) {
    FailImage(frame.path.string(), "is " + std::to_string(png.width) + "x" + std::to_string(png.height) +
                                       " pixels; the camera in capture.yaml is " + std::to_string(camera.width_px) +
                                       "x" + std::to_string(camera.height_px));
  }
  if (png.channels != 1 && png.channels != 3) {
    FailImage(frame.path.string(), "has " + std::to_string(png.channels) + " channels; a target frame has 1 or 3");
  }
  cv::Mat samples(png.height, png.width, CV_16UC(png.channels), const_cast<uint16_t*>(png.samples.data()));
  // io::ReadPng16 gives RGB; OpenCV's grey conversion is told so.
  cv::Mat grey16;
  if (png.channels == 3) cv::cvtColor(samples, grey16, cv::COLOR_RGB2GRAY);
  else grey16 = samples;
  Frame out;
  grey16.convertTo(out.grey, CV_32F, 1.0 / (1 << capture.png_sample_shift));
  out.top_code = static_cast<double>(0xFFFF >> capture.png_sample_shift);
  return out;
}

// A photo from a folder: 8- or 16-bit integer, or float (then it must be finite).
Frame LoadPhoto(const fs::path& path) {
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) FailImage(path.string(), "cannot be read as an image (OpenCV imread)");
  Frame out;
  const cv::Mat grey = ToGrey(image, path.string());
  switch (grey.depth()) {
    case CV_8U: out.top_code = TopCodeOfSamples(image, 8); break;
    case CV_16U: out.top_code = TopCodeOfSamples(image, 16); break;
    case CV_32F:
    case CV_64F: out.top_code = 0; break;
    default: FailImage(path.string(), "has an unsupported sample type (8- or 16-bit integer or float images)");
  }
  grey.convertTo(out.grey, CV_32F);
  if (out.top_code <= 0) CheckFinite(out.grey, path.string());
  return out;
}

// Percentile stretch to 8 bits (see kStretch*Percentile).
cv::Mat Stretch8(const cv::Mat& grey) {
  std::vector<float> values;
  values.reserve(grey.total());
  for (int y = 0; y < grey.rows; ++y) values.insert(values.end(), grey.ptr<float>(y), grey.ptr<float>(y) + grey.cols);
  auto percentile = [&](double p) {
    const size_t k = std::min(values.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(values.size())));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return static_cast<double>(values[k]);
  };
  const double lo = percentile(kStretchLowPercentile), hi = percentile(kStretchHighPercentile);
  cv::Mat out;
  if (!(hi > lo)) return cv::Mat::zeros(grey.size(), CV_8U);  // a flat image: nothing to find
  grey.convertTo(out, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  return out;
}

cv::Mat CameraMatrix(const CameraIntrinsics& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}
cv::Mat Distortion(const CameraIntrinsics& c) {
  cv::Mat d(1, acquisition::kDistortionCoefficients, CV_64F);
  for (int i = 0; i < acquisition::kDistortionCoefficients; ++i) d.at<double>(i) = c.distortion[static_cast<size_t>(i)];
  return d;
}

// One image to detect in.
struct Task {
  std::string name;  // as ViewObservations::image
  fs::path path;
  ViewKind kind = ViewKind::kIntrinsics;
  int position = -1;
  std::optional<Pose> nominal_camera_from_board;  // positions of a capture
};

// What every image of a run shares.
struct Context {
  const CalibrationBoard* board = nullptr;
  DetectOptions options;
  cv::Ptr<cv::aruco::CharucoBoard> charuco;  // for a ChArUco board
  std::optional<CameraIntrinsics> camera;    // nominal, for PnP (a guess for a folder)
};

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const CalibrationBoard& board) {
  const auto& names = acquisition::ArucoDictionaryNames();
  const auto it = std::find(names.begin(), names.end(), board.dictionary());
  NFP_CHECK(it != names.end());  // CalibrationBoard::Charuco validated it
  // Exactly as acquisition/board.cc and its tests create it (float lengths).
  return cv::aruco::CharucoBoard::create(board.squares_x(), board.squares_y(),
                                         static_cast<float>(board.square_length_m()),
                                         static_cast<float>(board.marker_length_m()),
                                         cv::aruco::getPredefinedDictionary(static_cast<int>(it - names.begin())));
}

// Bilinear sample of a float image, clamped to its border.
double Sample(const cv::Mat& grey, const cv::Point2f& p) {
  const float x = std::clamp(p.x, 0.0f, static_cast<float>(grey.cols - 1));
  const float y = std::clamp(p.y, 0.0f, static_cast<float>(grey.rows - 1));
  const int x0 = std::min(static_cast<int>(x), grey.cols - 2 < 0 ? 0 : grey.cols - 2);
  const int y0 = std::min(static_cast<int>(y), grey.rows - 2 < 0 ? 0 : grey.rows - 2);
  const int x1 = std::min(x0 + 1, grey.cols - 1), y1 = std::min(y0 + 1, grey.rows - 1);
  const double fx = x - static_cast<double>(x0), fy = y - static_cast<double>(y0);
  return (1 - fy) * ((1 - fx) * grey.at<float>(y0, x0) + fx * grey.at<float>(y0, x1)) +
         fy * ((1 - fx) * grey.at<float>(y1, x0) + fx * grey.at<float>(y1, x1));
}

std::vector<cv::Point2f> Project(const CameraIntrinsics& camera, const Pose& camera_from_board,
                                 const CalibrationBoard& board, const std::vector<int>& ids) {
  std::vector<cv::Point2f> out;
  for (int id : ids) {
    const Eigen::Vector3d p = camera_from_board * board.corners_in_board()[static_cast<size_t>(id)];
    const Eigen::Vector2d px = p.z() > 0 ? camera.Project(p) : Eigen::Vector2d::Constant(1e9);
    out.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
  }
  return out;
}

double RmsDistance(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::pow(a[i].x - b[i].x, 2) + std::pow(a[i].y - b[i].y, 2);
  return a.empty() ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(sum / static_cast<double>(a.size()));
}

// Numbers the corners findChessboardCornersSB found (its own row-major order,
// starting at whichever end it chose) as the board does. Candidates are the
// symmetries of the corner grid (reversals of rows and columns; for a square
// grid also transposes). The camera sees the printed face, so the board's x
// and y axes keep their handedness in the image (x right, y down head-on):
// that rules out the mirror images. The square diagonally beyond corner 0 is
// black: with cols + rows odd that rules out the 180-degree turn. What is
// left is ambiguous; the nominal pose (positions) decides, else OpenCV's
// numbering is kept among the candidates and the view is flagged.
std::vector<cv::Point2f> OrientChessboard(const std::vector<cv::Point2f>& found, const CalibrationBoard& board,
                                          const cv::Mat& grey, const Task& task, const Context& ctx,
                                          ViewDiagnostics& diag) {
  const int cols = board.inner_corners_x(), rows = board.inner_corners_y();
  struct Candidate {
    std::vector<cv::Point2f> pts;
  };
  std::vector<Candidate> candidates;
  for (int transpose = 0; transpose < (cols == rows ? 2 : 1); ++transpose) {
    for (int flip_x = 0; flip_x < 2; ++flip_x) {
      for (int flip_y = 0; flip_y < 2; ++flip_y) {
        Candidate c;
        for (int r = 0; r < rows; ++r) {
          for (int col = 0; col < cols; ++col) {
            int cc = flip_x ? cols - 1 - col : col, rr = flip_y ? rows - 1 - r : r;
            if (transpose) std::swap(cc, rr);
            c.pts.push_back(found[static_cast<size_t>(rr * cols + cc)]);
          }
        }
        const cv::Point2f ax = c.pts[static_cast<size_t>(cols - 1)] - c.pts[0];
        const cv::Point2f ay = c.pts[static_cast<size_t>((rows - 1) * cols)] - c.pts[0];
        if (ax.x * ay.y - ax.y * ay.x <= 0) continue;  // a mirror image
        // Mean grey of the squares that should be white minus the black ones.
        double white = 0, black = 0;
        for (int r = 0; r + 1 < rows; ++r) {
          for (int col = 0; col + 1 < cols; ++col) {
            const size_t k = static_cast<size_t>(r * cols + col);
            const cv::Point2f centre = 0.25f * (c.pts[k] + c.pts[k + 1] + c.pts[k + static_cast<size_t>(cols)] +
                                                c.pts[k + static_cast<size_t>(cols) + 1]);
            ((r + col) % 2 == 0 ? black : white) += Sample(grey, centre);
          }
        }
        if (white > black) candidates.push_back(std::move(c));
      }
    }
  }
  if (candidates.empty()) return {};  // no consistent numbering: treat as not found
  if (candidates.size() == 1) return candidates[0].pts;
  diag.orientation_ambiguous = true;
  if (task.nominal_camera_from_board && ctx.camera) {
    std::vector<int> all(static_cast<size_t>(cols * rows));
    for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
    const auto predicted = Project(*ctx.camera, *task.nominal_camera_from_board, board, all);
    size_t best = 0;
    double best_rms = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < candidates.size(); ++i) {
      const double rms = RmsDistance(candidates[i].pts, predicted);
      if (rms < best_rms) best_rms = rms, best = i;
    }
    return candidates[best].pts;
  }
  for (const Candidate& c : candidates) {
    if (c.pts[0] == found[0]) return c.pts;  // OpenCV's own numbering
  }
  return candidates[0].pts;
}

cv::Point2f Apply(const cv::Mat& h, double x, double y) {
  const double w = h.at<double>(2, 0) * x + h.at<double>(2, 1) * y + h.at<double>(2, 2);
  return {static_cast<float>((h.at<double>(0, 0) * x + h.at<double>(0, 1) * y + h.at<double>(0, 2)) / w),
          static_cast<float>((h.at<double>(1, 0) * x + h.at<double>(1, 1) * y + h.at<double>(1, 2)) / w)};
}

// How far each interior corner lies from where its eight neighbours put it
// (a homography fitted to them, which lens distortion barely bends over two
// squares): RMS over the corners, pixels. Detector noise in a corner shows
// here; a smooth board image does not. NaN with no interior corner.
double GridResidualRms(const std::vector<cv::Point2f>& pts, int cols, int rows) {
  double sum = 0;
  int n = 0;
  for (int r = 1; r + 1 < rows; ++r) {
    for (int c = 1; c + 1 < cols; ++c) {
      std::vector<cv::Point2f> plane, image;
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          if (dr == 0 && dc == 0) continue;
          plane.emplace_back(static_cast<float>(dc), static_cast<float>(dr));
          image.push_back(pts[static_cast<size_t>((r + dr) * cols + c + dc)]);
        }
      }
      const cv::Mat h = cv::findHomography(plane, image, 0);
      if (h.empty()) continue;
      const cv::Point2f predicted = Apply(h, 0, 0);
      const cv::Point2f d = predicted - pts[static_cast<size_t>(r * cols + c)];
      sum += d.x * d.x + d.y * d.y;
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : std::numeric_limits<double>::quiet_NaN();
}

// Two OpenCV detectors, and the more accurate corners of those that find the
// board: findChessboardCornersSB (EXHAUSTIVE finds more grazing boards;
// ACCURACY, upsampling, is left out: after RefineMasked it changes no corner
// by more than 1e-4 px on the default rig and makes detection 4x slower,
// measured with OpenCV 4.6) and the classic findChessboardCorners (adaptive
// threshold, quad linking) with cornerSubPix, which finds boards in real
// photos that SB misses (OpenCV's own left04.jpg and left05.jpg sample
// photos). Both give every inner corner or nothing.
void DetectChessboard(const cv::Mat& img8, const cv::Mat& grey, const Task& task, const Context& ctx,
                      std::vector<int>& ids, std::vector<cv::Point2f>& pixels, ViewDiagnostics& diag) {
  const CalibrationBoard& board = *ctx.board;
  const cv::Size size(board.inner_corners_x(), board.inner_corners_y());
  struct Found {
    const char* detector;
    std::vector<cv::Point2f> pts;
  };
  std::vector<Found> found;
  std::vector<cv::Point2f> sb;
  if (cv::findChessboardCornersSB(img8, size, sb, cv::CALIB_CB_EXHAUSTIVE)) found.push_back({"sb", sb});
  std::vector<cv::Point2f> classic;
  if (cv::findChessboardCorners(img8, size, classic, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    // cornerSubPix's window: OpenCV's calibration sample's 11 x 11, shrunk
    // to stay within the nearest neighbour's half-distance on small boards.
    double spacing = std::numeric_limits<double>::infinity();
    for (int r = 0; r < size.height; ++r) {
      for (int c = 0; c + 1 < size.width; ++c) {
        const size_t k = static_cast<size_t>(r * size.width + c);
        spacing = std::min(spacing, static_cast<double>(cv::norm(classic[k + 1] - classic[k])));
      }
    }
    const int win = std::clamp(static_cast<int>(std::floor(kChessboardWindowFraction * spacing)), kMinWindowPx, 5);
    cv::cornerSubPix(img8, classic, cv::Size(win, win), cv::Size(-1, -1), kSubPixCriteria);
    found.push_back({"classic", classic});
  }
  const Found* best = nullptr;
  double best_rms = std::numeric_limits<double>::infinity();
  for (const Found& f : found) {
    const double rms = GridResidualRms(f.pts, size.width, size.height);
    if (!best || rms < best_rms) best = &f, best_rms = rms;
  }
  if (!best) return;
  diag.detector = best->detector;
  diag.grid_residual_rms_px = best_rms;
  pixels = OrientChessboard(best->pts, board, grey, task, ctx, diag);
  for (size_t k = 0; k < pixels.size(); ++k) ids.push_back(static_cast<int>(k));
}

void DetectCharuco(const cv::Mat& img8, const Context& ctx, std::vector<int>& ids, std::vector<cv::Point2f>& pixels,
                   ViewDiagnostics& diag) {
  const auto params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(img8, ctx.charuco->dictionary, marker_corners, marker_ids, params, rejected);
  if (marker_ids.empty()) return;
  const cv::Ptr<cv::aruco::Board> as_board = ctx.charuco.staticCast<cv::aruco::Board>();
  cv::aruco::refineDetectedMarkers(img8, as_board, marker_corners, marker_ids, rejected, cv::noArray(), cv::noArray(),
                                   10.f, 3.f, true, cv::noArray(), params);
  diag.markers_found = static_cast<int>(marker_ids.size());
  std::vector<cv::Point2f> corners;
  std::vector<int> corner_ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, img8, ctx.charuco, corners, corner_ids);
  std::vector<size_t> order(corner_ids.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return corner_ids[a] < corner_ids[b]; });
  for (size_t i : order) {
    if (!ids.empty() && ids.back() == corner_ids[i]) continue;
    ids.push_back(corner_ids[i]);
    pixels.push_back(corners[i]);
  }
}

// Board plane (metres) to image, from the found corners (lens distortion
// ignored: used for sizes and masks only). Empty with fewer than 4 corners.
cv::Mat BoardHomography(const CalibrationBoard& board, const std::vector<int>& ids,
                        const std::vector<cv::Point2f>& pixels) {
  if (ids.size() < 4) return {};
  std::vector<cv::Point2f> plane;
  for (int id : ids) {
    const Eigen::Vector3d& p = board.corners_in_board()[static_cast<size_t>(id)];
    plane.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  return cv::findHomography(plane, pixels, 0);
}


// The homography of the board plane near corner `i`: fitted to the found
// corners within 1.5 squares (a 3 x 3 neighbourhood), so lens distortion,
// which bends the board's image over its whole extent, barely matters;
// the global one where fewer than 5 neighbours were found.
cv::Mat LocalHomography(const CalibrationBoard& board, const std::vector<int>& ids,
                        const std::vector<cv::Point2f>& pixels, size_t i, const cv::Mat& global) {
  const double s = board.square_length_m();
  const Eigen::Vector3d& c = board.corners_in_board()[static_cast<size_t>(ids[i])];
  std::vector<cv::Point2f> plane, image;
  for (size_t k = 0; k < ids.size(); ++k) {
    const Eigen::Vector3d& p = board.corners_in_board()[static_cast<size_t>(ids[k])];
    if (std::abs(p.x() - c.x()) < 1.5 * s && std::abs(p.y() - c.y()) < 1.5 * s) {
      plane.emplace_back(static_cast<float>(p.x() - c.x()), static_cast<float>(p.y() - c.y()));
      image.push_back(pixels[k]);
    }
  }
  if (plane.size() >= 5) {
    cv::Mat h = cv::findHomography(plane, image, 0);
    if (!h.empty()) return h;
  }
  // The global homography, re-centred on the corner.
  const cv::Mat shift = (cv::Mat_<double>(3, 3) << 1, 0, c.x(), 0, 1, c.y(), 0, 0, 1);
  return global * shift;
}

// The sub-pixel refinement of one corner: Forstner's criterion, as
// cv::cornerSubPix uses it (at the corner p, every image gradient g at q is
// orthogonal to q - p, so p solves sum g g^T p = sum g g^T q), over the
// pixels whose board coordinates lie within kWindowSquares of the corner,
// leaving out every pixel nearer than kMarkerMarginPx to a ChArUco marker.
// cornerSubPix has no mask: its square window must fit in the gap between
// the corner and the markers, which foreshortening shrinks to a pixel or two
// (66-degree views had corners 1.5 px off); the mask follows the gap's shape.
// Returns false when the pixels do not constrain both directions.
constexpr double kWindowSquares = 0.45;  // half-width; the next corner's edges start at 0.5
// The pixel footprint and the 3x3 Sobel reach 1.5 px from an edge; measured
// on the default rig: 1.5 px gives 0.051 px RMS, 1.25 and 2.0 are worse.
constexpr double kMarkerMarginPx = 1.5;
constexpr int kRefineIterations = 20;
constexpr double kRefineStepPx = 1e-3;  // converged
bool RefineMasked(const cv::Mat& gx, const cv::Mat& gy, const CalibrationBoard& board, const cv::Mat& local,
                  int id, cv::Point2f& corner) {
  const double s = board.square_length_m();
  const Eigen::Vector3d& c = board.corners_in_board()[static_cast<size_t>(id)];
  // Markers of the squares around the corner, in the image.
  std::vector<std::vector<cv::Point2f>> markers;
  for (const acquisition::BoardMarker& m : board.markers()) {
    const Eigen::Vector3d centre = 0.5 * (m.corners_in_board[0] + m.corners_in_board[2]);
    if (std::abs(centre.x() - c.x()) > s || std::abs(centre.y() - c.y()) > s) continue;
    std::vector<cv::Point2f> poly;
    for (const Eigen::Vector3d& q : m.corners_in_board) poly.push_back(Apply(local, q.x() - c.x(), q.y() - c.y()));
    markers.push_back(std::move(poly));
  }
  const double r = kWindowSquares * s;
  float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
  for (const auto& [dx, dy] : {std::pair{-r, -r}, {r, -r}, {r, r}, {-r, r}}) {
    const cv::Point2f p = Apply(local, dx, dy);
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  // Sobel needs a one-pixel border; a window reaching outside the image is cut.
  const int u0 = std::max(1, static_cast<int>(std::floor(x0))), v0 = std::max(1, static_cast<int>(std::floor(y0)));
  const int u1 = std::min(gx.cols - 2, static_cast<int>(std::ceil(x1)));
  const int v1 = std::min(gx.rows - 2, static_cast<int>(std::ceil(y1)));
  if (u1 - u0 > 400 || v1 - v0 > 400) return false;  // a degenerate homography
  const cv::Mat inverse = local.inv();
  const cv::Point2f start = Apply(local, 0, 0);
  Eigen::Vector2d p(corner.x, corner.y);
  // cornerSubPix's iteration: the window and mask follow the estimate, so
  // they stay point-symmetric about it (the two markers are), with a
  // Gaussian weight that fades the window's edge.
  const double sigma = 0.5 * r;
  for (int iteration = 0; iteration < kRefineIterations; ++iteration) {
    const cv::Point2f offset(static_cast<float>(p.x()) - start.x, static_cast<float>(p.y()) - start.y);
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const cv::Point2f q(static_cast<float>(u) - offset.x, static_cast<float>(v) - offset.y);
        const cv::Point2f on_board = Apply(inverse, q.x, q.y);
        if (std::abs(on_board.x) > r || std::abs(on_board.y) > r) continue;
        bool near_marker = false;
        for (const auto& poly : markers) near_marker |= cv::pointPolygonTest(poly, q, true) > -kMarkerMarginPx;
        if (near_marker) continue;
        const double w = std::exp(-(on_board.x * on_board.x + on_board.y * on_board.y) / (2 * sigma * sigma));
        const Eigen::Vector2d g(gx.at<float>(v, u), gy.at<float>(v, u));
        const Eigen::Matrix2d ggt = w * g * g.transpose();
        a += ggt;
        b += ggt * Eigen::Vector2d(u, v);
      }
    }
    // Both edge directions must be seen: the smaller eigenvalue well above zero.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(a);
    if (!(eig.eigenvalues()(0) > 1e-3 * eig.eigenvalues()(1))) return false;
    const Eigen::Vector2d next = a.ldlt().solve(b);
    const double step = (next - p).norm();
    p = next;
    if (!(step < kMaxRefineShiftPx)) return false;
    if (step < kRefineStepPx) break;
  }
  corner = cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
  return true;
}

// Refines every corner (RefineMasked, or cv::cornerSubPix with a window that
// fits the gap when not `masked`); corners that run away are dropped.
void RefineCorners(const cv::Mat& grey, const cv::Mat& homography, const Context& ctx, std::vector<int>& ids,
                   std::vector<cv::Point2f>& pixels, ViewDiagnostics& diag) {
  const CalibrationBoard& board = *ctx.board;
  const double s = board.square_length_m();
  cv::Mat gx, gy;
  if (ctx.options.masked_refinement) {
    cv::Sobel(grey, gx, CV_32F, 1, 0, 3);
    cv::Sobel(grey, gy, CV_32F, 0, 1, 3);
  }
  std::vector<int> kept_ids;
  std::vector<cv::Point2f> kept;
  double shift2 = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    const cv::Point2f before = pixels[i];
    cv::Point2f after = before;
    const cv::Mat local = LocalHomography(board, ids, pixels, i, homography);
    if (ctx.options.masked_refinement) {
      if (!RefineMasked(gx, gy, board, local, ids[i], after)) {
        ++diag.corners_dropped;
        continue;
      }
    } else {
      // Local scale: the shortest image distance to the four neighbouring corners' places.
      double square_px = std::numeric_limits<double>::infinity();
      const cv::Point2f here = Apply(local, 0, 0);
      for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        square_px = std::min(square_px, cv::norm(Apply(local, dx * s, dy * s) - here));
      }
      const double half = board.type() == BoardType::kChessboard
                              ? kChessboardWindowFraction * square_px
                              : (s - board.marker_length_m()) / 2 / s * square_px - kCharucoGapMarginPx;
      const int win = std::clamp(static_cast<int>(std::floor(half)), kMinWindowPx, kMaxWindowPx);
      const double bx = before.x, by = before.y;
      // The window must lie inside the image, with the gradient's one-pixel border.
      if (bx - win < 1 || by - win < 1 || bx + win > grey.cols - 2 || by + win > grey.rows - 2) {
        ++diag.corners_dropped;
        continue;
      }
      std::vector<cv::Point2f> one{before};
      cv::cornerSubPix(grey, one, cv::Size(win, win), cv::Size(-1, -1), kSubPixCriteria);
      after = one[0];
    }
    const double moved = cv::norm(after - before);
    if (!(moved <= kMaxRefineShiftPx)) {
      ++diag.corners_dropped;
      continue;
    }
    shift2 += moved * moved;
    kept_ids.push_back(ids[i]);
    kept.push_back(after);
  }
  diag.refine_shift_rms_px = kept.empty() ? std::numeric_limits<double>::quiet_NaN()
                                          : std::sqrt(shift2 / static_cast<double>(kept.size()));
  ids = std::move(kept_ids);
  pixels = std::move(kept);
}

// Drops the corners whose own pixels (the 2 x 2 around the point) are all at
// the top code: there the saddle between the squares is clipped, and with it
// what locates the corner. Clipping elsewhere is harmless: a chessboard
// corner's image is point-symmetric about the corner, so is any monotone
// function of it (clipping is one), and Forstner's point with it.
void DropClippedCorners(const Frame& frame, std::vector<int>& ids, std::vector<cv::Point2f>& pixels,
                        ViewDiagnostics& diag) {
  const cv::Mat& g = frame.grey;
  const float top = static_cast<float>(frame.top_code);
  std::vector<int> kept_ids;
  std::vector<cv::Point2f> kept;
  for (size_t i = 0; i < ids.size(); ++i) {
    const int x0 = std::clamp(static_cast<int>(std::floor(pixels[i].x)), 0, g.cols - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(pixels[i].y)), 0, g.rows - 1);
    const int x1 = std::min(x0 + 1, g.cols - 1), y1 = std::min(y0 + 1, g.rows - 1);
    const bool clipped = g.at<float>(y0, x0) >= top && g.at<float>(y0, x1) >= top && g.at<float>(y1, x0) >= top &&
                         g.at<float>(y1, x1) >= top;
    if (clipped) {
      ++diag.saturated_corners;
      continue;
    }
    kept_ids.push_back(ids[i]);
    kept.push_back(pixels[i]);
  }
  ids = std::move(kept_ids);
  pixels = std::move(kept);
}

// Variance of the Laplacian (8-bit scale) and the saturated share, over `mask`.
// The board's edges per pixel fall as its squares grow, and the variance of
// the Laplacian with them: it is scaled to squares of kReferenceSquarePx (the
// default rig's head-on 35 px) so one threshold serves every distance.
constexpr double kReferenceSquarePx = 35;
void MeasureImage(const cv::Mat& img8, const Frame& frame, const cv::Mat& mask, double square_px,
                  ViewDiagnostics& diag) {
  cv::Mat laplacian;
  cv::Laplacian(img8, laplacian, CV_64F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(laplacian, mean, stddev, mask);
  diag.sharpness = stddev[0] * stddev[0] * (square_px > 0 ? square_px / kReferenceSquarePx : 1.0);
  if (frame.top_code > 0) {
    const cv::Mat saturated = frame.grey >= static_cast<float>(frame.top_code);
    const double n = mask.empty() ? static_cast<double>(frame.grey.total()) : cv::countNonZero(mask);
    const cv::Mat counted = mask.empty() ? saturated : (saturated & mask);
    diag.saturated_fraction = n > 0 ? cv::countNonZero(counted) / n : 0.0;
  }
}

// The pattern's outline through the homography, as a mask.
cv::Mat BoardMask(const CalibrationBoard& board, const cv::Mat& homography, cv::Size size) {
  const Eigen::Vector2d lo = board.pattern_min_m(), hi = board.pattern_max_m();
  std::vector<cv::Point> outline;
  for (const auto& [x, y] : {std::pair{lo.x(), lo.y()}, {hi.x(), lo.y()}, {hi.x(), hi.y()}, {lo.x(), hi.y()}}) {
    const cv::Point2f p = Apply(homography, x, y);
    // Clamp far-off points (a nearly edge-on homography) so the polygon stays drawable.
    outline.emplace_back(static_cast<int>(std::lround(std::clamp(p.x, -1e5f, 1e5f))),
                         static_cast<int>(std::lround(std::clamp(p.y, -1e5f, 1e5f))));
  }
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  cv::fillConvexPoly(mask, outline, cv::Scalar(255));
  return mask;
}

// Tilt of the board from the camera axis, degrees (PnP with `camera`).
double BoardTiltDeg(const CalibrationBoard& board, const CameraIntrinsics& camera, const std::vector<int>& ids,
                    const std::vector<cv::Point2f>& pixels) {
  if (ids.size() < 4) return std::numeric_limits<double>::quiet_NaN();
  std::vector<cv::Point3f> object;
  for (int id : ids) {
    const Eigen::Vector3d& p = board.corners_in_board()[static_cast<size_t>(id)];
    object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  }
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, pixels, CameraMatrix(camera), Distortion(camera), rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  const double cos_tilt = std::clamp(std::abs(r.at<double>(2, 2)), 0.0, 1.0);
  return std::acos(cos_tilt) * 180.0 / std::numbers::pi;
}

ViewObservations DetectOne(const Task& task, const Frame& frame, const Context& ctx) {
  const CalibrationBoard& board = *ctx.board;
  const DetectOptions& o = ctx.options;
  ViewObservations v;
  v.image = task.name;
  v.kind = task.kind;
  v.position = task.position;
  v.width_px = frame.grey.cols;
  v.height_px = frame.grey.rows;
  ViewDiagnostics& d = v.diagnostics;
  d.corners_possible = static_cast<int>(board.corners_in_board().size());

  const cv::Mat img8 = Stretch8(frame.grey);
  std::vector<int> ids;
  std::vector<cv::Point2f> pixels;
  if (board.type() == BoardType::kChessboard) DetectChessboard(img8, frame.grey, task, ctx, ids, pixels, d);
  else DetectCharuco(img8, ctx, ids, pixels, d);

  cv::Mat homography = BoardHomography(board, ids, pixels);
  if (o.refine_corners && !homography.empty()) {
    RefineCorners(frame.grey, homography, ctx, ids, pixels, d);
    homography = BoardHomography(board, ids, pixels);
  }
  if (frame.top_code > 0) DropClippedCorners(frame, ids, pixels, d);
  d.corners_found = static_cast<int>(ids.size());
  // Mean square size in pixels: the pattern's area through the homography over its squares.
  double square_px = 0;
  cv::Mat mask;
  if (!homography.empty()) {
    mask = BoardMask(board, homography, frame.grey.size());
    const Eigen::Vector2d lo = board.pattern_min_m(), hi = board.pattern_max_m();
    std::vector<cv::Point2f> outline;
    for (const auto& [x, y] : {std::pair{lo.x(), lo.y()}, {hi.x(), lo.y()}, {hi.x(), hi.y()}, {lo.x(), hi.y()}}) {
      outline.push_back(Apply(homography, x, y));
    }
    square_px = std::sqrt(std::abs(cv::contourArea(outline)) / (board.squares_x() * board.squares_y()));
  }
  MeasureImage(img8, frame, mask, square_px, d);
  if (ctx.camera) d.board_tilt_deg = BoardTiltDeg(board, *ctx.camera, ids, pixels);
  if (task.nominal_camera_from_board && ctx.camera && !ids.empty()) {
    d.nominal_offset_rms_px = RmsDistance(pixels, Project(*ctx.camera, *task.nominal_camera_from_board, board, ids));
  }

  std::vector<std::string> reasons;
  if (ids.empty()) {
    std::string r = "board not found";
    if (task.nominal_camera_from_board) {
      // Say how the nominal pose sees the board: grazing views are expected to fail.
      const Eigen::Vector3d n = task.nominal_camera_from_board->rotation.col(2);
      r += " (nominal tilt " + Fixed(std::acos(std::clamp(std::abs(n.z()), 0.0, 1.0)) * 180 / std::numbers::pi, 0) +
           " deg)";
    }
    reasons.push_back(r);
    v.faults.push_back(DetectionFault::kBoardNotFound);
  } else if (d.corners_found < o.min_corners) {
    reasons.push_back(std::to_string(d.corners_found) + " corners < " + std::to_string(o.min_corners));
    v.faults.push_back(DetectionFault::kTooFewCorners);
  }
  const int corners_seen = d.corners_found + d.saturated_corners;
  if (corners_seen > 0 && d.saturated_corners > o.max_saturated_fraction * corners_seen) {
    reasons.push_back("saturated (" + std::to_string(d.saturated_corners) + " of " + std::to_string(corners_seen) +
                      " corners clipped > " + Fixed(100 * o.max_saturated_fraction, 1) + " %)");
    v.faults.push_back(DetectionFault::kSaturated);
  }
  if (!ids.empty() && d.sharpness < o.min_sharpness) {
    reasons.push_back("blurred (sharpness " + Fixed(d.sharpness, 1) + " < " + Fixed(o.min_sharpness, 1) + ")");
    v.faults.push_back(DetectionFault::kBlurred);
  }
  if (d.board_tilt_deg > o.max_board_tilt_deg) {
    reasons.push_back("edge-on (" + Fixed(d.board_tilt_deg, 0) + " deg > " + Fixed(o.max_board_tilt_deg, 0) +
                      " deg)");
    v.faults.push_back(DetectionFault::kEdgeOn);
  }
  for (const std::string& r : reasons) v.reason += (v.reason.empty() ? "" : "; ") + r;
  v.usable = reasons.empty();
  v.ids = std::move(ids);
  for (const cv::Point2f& p : pixels) v.pixels.emplace_back(p.x, p.y);
  return v;
}

// Runs `detect(i)` for every task on `threads` threads; results in task order.
// The first failing task (in task order) rethrows its error.
std::vector<ViewObservations> RunAll(size_t n, int threads, const DetectProgress& progress,
                                     const std::function<ViewObservations(size_t)>& detect) {
  std::vector<ViewObservations> out(n);
  std::vector<std::exception_ptr> errors(n);
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex progress_mutex;
  int done = 0;
  auto worker = [&] {
    for (size_t i = next++; i < n; i = next++) {
      // Tasks after a failure are skipped; those before it still run, so the
      // error reported is the first in task order whatever the threads did.
      if (failed) continue;
      try {
        out[i] = detect(i);
      } catch (...) {
        errors[i] = std::current_exception();
        failed = true;
      }
      if (progress) {
        const std::lock_guard lock(progress_mutex);
        progress(++done, static_cast<int>(n));
      }
    }
  };
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int count = std::max(1, std::min(threads > 0 ? threads : hw, static_cast<int>(n)));
  std::vector<std::thread> pool;
  for (int t = 1; t < count; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return out;
}

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff";
}

[[noreturn]] void FailSpec(const std::string& spec, const std::string& part, const std::string& rule) {
  throw Error({.field = "board", .value = part, .rule = rule + " (in \"" + spec + "\")"});
}

int ParseCount(const std::string& spec, const std::string& part, const std::string& what) {
  int v = 0;
  const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
  if (ec != std::errc() || end != part.data() + part.size() || v < 2 || v > 1000) {
    FailSpec(spec, part, what + " must be an integer in [2, 1000]");
  }
  return v;
}

double ParseLength(const std::string& spec, const std::string& part, const std::string& what) {
  double v = 0;
  const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
  if (ec != std::errc() || end != part.data() + part.size() || !std::isfinite(v) || v <= 0 || v > 10) {
    FailSpec(spec, part, what + " must be a length in metres in (0, 10]");
  }
  return v;
}

std::pair<int, int> ParseSize(const std::string& spec, const std::string& part, const std::string& what) {
  const size_t x = part.find('x');
  if (x == std::string::npos) FailSpec(spec, part, what + " must be COLSxROWS, e.g. 9x6");
  return {ParseCount(spec, part.substr(0, x), what), ParseCount(spec, part.substr(x + 1), what)};
}

}  // namespace

void DetectOptions::Validate() const {
  auto bad = [](const char* field, double v, const char* rule) {
    throw Error({.section = "detect", .field = field, .value = std::to_string(v), .rule = rule});
  };
  if (min_corners < 4) bad("min_corners", min_corners, "must be >= 4 (a pose needs 4 points)");
  if (!std::isfinite(min_sharpness) || min_sharpness < 0) bad("min_sharpness", min_sharpness, "must be finite and >= 0");
  if (!(max_saturated_fraction >= 0 && max_saturated_fraction <= 1)) {
    bad("max_saturated_fraction", max_saturated_fraction, "must be in [0, 1]");
  }
  if (!(max_board_tilt_deg > 0 && max_board_tilt_deg <= 90)) {
    bad("max_board_tilt_deg", max_board_tilt_deg, "must be in (0, 90]");
  }
  if (threads < 0) bad("threads", threads, "must be >= 0 (0: all cores)");
}

std::vector<ViewObservations> DetectCapture(const acquisition::CaptureManifest& capture, const DetectOptions& options,
                                            const DetectProgress& progress) {
  options.Validate();
  Context ctx;
  ctx.board = &capture.board;
  ctx.options = options;
  ctx.camera = capture.nominal_camera;
  if (capture.board.type() == BoardType::kCharuco) ctx.charuco = MakeCharucoBoard(capture.board);
  std::vector<Task> tasks;
  std::vector<const acquisition::CaptureFrame*> frames;
  for (const auto& f : capture.intrinsics) {
    tasks.push_back({.name = f.file, .path = f.path, .kind = ViewKind::kIntrinsics});
    frames.push_back(&f);
  }
  for (size_t i = 0; i < capture.positions.size(); ++i) {
    const auto& f = capture.positions[i].target;
    tasks.push_back({.name = f.file,
                     .path = f.path,
                     .kind = ViewKind::kPosition,
                     .position = static_cast<int>(i),
                     .nominal_camera_from_board = capture.NominalCameraFromLuminaire(i) * capture.luminaire_from_board});
    frames.push_back(&f);
  }
  return RunAll(tasks.size(), options.threads, progress,
                [&](size_t i) { return DetectOne(tasks[i], LoadCaptureFrame(*frames[i], capture), ctx); });
}

std::vector<ViewObservations> DetectImageFolder(const fs::path& dir, const CalibrationBoard& board,
                                                const DetectOptions& options, const DetectProgress& progress) {
  options.Validate();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error({.file = dir.string(), .rule = "is not a directory"});
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && IsImageFile(e.path())) files.push_back(e.path());
  }
  if (ec) throw Error({.file = dir.string(), .rule = "cannot be listed: " + ec.message()});
  if (files.empty()) {
    throw Error({.file = dir.string(), .rule = "holds no images (.png, .jpg, .jpeg, .tif, .tiff)"});
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  // Every image must have the first one's size: one camera, one calibration.
  const Frame first = LoadPhoto(files[0]);
  const cv::Size size = first.grey.size();
  Context ctx;
  ctx.board = &board;
  ctx.options = options;
  if (board.type() == BoardType::kCharuco) ctx.charuco = MakeCharucoBoard(board);
  // No camera is known: tilt comes from a guess, the principal point at the
  // centre and a focal length of the image diagonal (a 53-degree diagonal
  // field of view, a normal lens); good to a few degrees for the edge-on test.
  CameraIntrinsics guess;
  guess.width_px = size.width;
  guess.height_px = size.height;
  guess.fx = guess.fy = std::hypot(size.width, size.height);
  guess.cx = (size.width - 1) / 2.0;
  guess.cy = (size.height - 1) / 2.0;
  ctx.camera = guess;
  return RunAll(files.size(), options.threads, progress, [&](size_t i) {
    Task task{.name = files[i].filename().string(), .path = files[i], .kind = ViewKind::kIntrinsics};
    const Frame frame = i == 0 ? first : LoadPhoto(files[i]);
    if (frame.grey.size() != size) {
      FailImage(files[i].string(), "is " + std::to_string(frame.grey.cols) + "x" + std::to_string(frame.grey.rows) +
                                       " pixels; " + files[0].filename().string() + " is " +
                                       std::to_string(size.width) + "x" + std::to_string(size.height) +
                                       ": the images of one folder must come from one camera");
    }
    return DetectOne(task, frame, ctx);
  });
}

acquisition::CalibrationBoard ParseBoardSpec(const std::string& spec) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t colon = spec.find(':', start);
    parts.push_back(spec.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const std::string& type = parts[0];
  if (type == "chessboard") {
    if (parts.size() != 3) FailSpec(spec, spec, "a chessboard is chessboard:COLSxROWS:SQUARE_M (inner corners)");
    const auto [cols, rows] = ParseSize(spec, parts[1], "the inner corners");
    return CalibrationBoard::Chessboard(cols, rows, ParseLength(spec, parts[2], "the square"));
  }
  if (type == "charuco") {
    if (parts.size() != 5) {
      FailSpec(spec, spec, "a ChArUco board is charuco:SQUARES_XxSQUARES_Y:SQUARE_M:MARKER_M:DICTIONARY");
    }
    const auto [sx, sy] = ParseSize(spec, parts[1], "the squares");
    const double square = ParseLength(spec, parts[2], "the square");
    const double marker = ParseLength(spec, parts[3], "the marker");
    if (marker >= square) FailSpec(spec, parts[3], "the marker must be smaller than the square");
    const auto& names = acquisition::ArucoDictionaryNames();
    if (std::find(names.begin(), names.end(), parts[4]) == names.end()) {
      FailSpec(spec, parts[4], "the dictionary must be one of OpenCV's predefined names, e.g. DICT_5X5_100");
    }
    return CalibrationBoard::Charuco(sx, sy, square, marker, parts[4]);
  }
  FailSpec(spec, type, "the board type must be chessboard or charuco");
}

}  // namespace nfp::calibration
