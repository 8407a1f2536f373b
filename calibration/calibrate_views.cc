// Steps 1-4 of Calibrate(): check the input views, keep the usable ones,
// start the camera (cv::calibrateCamera) and the solver's parameters.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "calibrate_internal.h"
#include "nfp/core/error.h"

namespace nfp::calibration::internal {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

[[noreturn]] void ViewError(const ViewObservations& v, size_t i, const std::string& field, const std::string& value,
                            const std::string& rule) {
  throw Error({.file = v.image.empty() ? "view " + std::to_string(i) : v.image, .field = field, .value = value,
               .rule = rule});
}

// The views cv::calibrateCamera starts from: all of them up to
// kMaxStartViews, else that many evenly spread, the intrinsics views (varied
// tilts, made for it) up to half of them first. calibrateCamera's
// Levenberg-Marquardt solves dense normal equations over every view's pose,
// cubic in the views (issue 16: 75 % of calibrating 160 positions); a start
// needs only enough views to fix the camera, and the bundle adjustment then
// refines every view. 100 keeps the default rig's 92 views whole.
constexpr size_t kMaxStartViews = 100;

std::vector<size_t> StartSample(const std::vector<ViewData>& data) {
  std::vector<size_t> all(data.size());
  for (size_t j = 0; j < data.size(); ++j) all[j] = j;
  if (data.size() <= kMaxStartViews) return all;
  std::vector<size_t> intrinsics, positions;
  for (size_t j = 0; j < data.size(); ++j) (data[j].position ? positions : intrinsics).push_back(j);
  auto spread = [](const std::vector<size_t>& from, size_t count, std::vector<size_t>& to) {
    count = std::min(count, from.size());
    for (size_t i = 0; i < count; ++i) to.push_back(from[i * from.size() / count]);
  };
  std::vector<size_t> out;
  spread(intrinsics, kMaxStartViews / 2, out);
  spread(positions, kMaxStartViews - out.size(), out);
  if (out.size() < kMaxStartViews) {  // few positions: more intrinsics views
    out.clear();
    spread(positions, kMaxStartViews / 2, out);
    spread(intrinsics, kMaxStartViews - out.size(), out);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

// Step 1: the views must agree with each other and the capture (sizes, ids,
// finite pixels inside the image, one target view per position). Throws
// nfp::Error naming the view and the field.
CheckedViews CheckViews(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                        const acquisition::CalibrationBoard& board, CalibrateSummary& summary) {
  if (views.empty()) throw Error({.field = "views", .rule = "no views to calibrate from"});
  CheckedViews out;
  const int width = out.width = views[0].width_px, height = out.height = views[0].height_px;
  if (capture && (width != capture->nominal_camera.width_px || height != capture->nominal_camera.height_px)) {
    ViewError(views[0], 0, "width_px x height_px", std::to_string(width) + "x" + std::to_string(height),
              "must equal the capture's camera, " + std::to_string(capture->nominal_camera.width_px) + "x" +
                  std::to_string(capture->nominal_camera.height_px));
  }
  const auto& corners = board.corners_in_board();
  std::vector<int>& seen_position = out.view_of_position;
  seen_position.assign(capture ? capture->positions.size() : 0, -1);
  bool position_without_capture = false;
  for (size_t i = 0; i < views.size(); ++i) {
    const ViewObservations& v = views[i];
    if (v.width_px != width || v.height_px != height) {
      ViewError(v, i, "width_px x height_px", std::to_string(v.width_px) + "x" + std::to_string(v.height_px),
                "all views must have the size of the first, " + std::to_string(width) + "x" + std::to_string(height));
    }
    if (!(width > 0 && height > 0)) ViewError(v, i, "width_px", std::to_string(width), "must be > 0");
    if (v.ids.size() != v.pixels.size()) {
      ViewError(v, i, "ids", std::to_string(v.ids.size()), "must have one id per pixel (" + std::to_string(v.pixels.size()) + ")");
    }
    for (size_t k = 0; k < v.ids.size(); ++k) {
      if (v.ids[k] < 0 || v.ids[k] >= static_cast<int>(corners.size()) || (k > 0 && v.ids[k] <= v.ids[k - 1])) {
        ViewError(v, i, "ids[" + std::to_string(k) + "]", std::to_string(v.ids[k]),
                  "ids must ascend without duplicates, within the board's " + std::to_string(corners.size()) + " corners");
      }
      const Eigen::Vector2d& p = v.pixels[k];
      if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
        ViewError(v, i, "pixels[" + std::to_string(k) + "]", Fixed(p.x(), 3) + ", " + Fixed(p.y(), 3),
                  "corner pixels must be finite (NaN or Inf from detection)");
      }
      if (p.x() < -1 || p.y() < -1 || p.x() > width || p.y() > height) {
        ViewError(v, i, "pixels[" + std::to_string(k) + "]", Fixed(p.x(), 3) + ", " + Fixed(p.y(), 3),
                  "corner pixels must lie in the image");
      }
    }
    if (v.kind == ViewKind::kPosition && capture) {
      if (v.position < 0 || v.position >= static_cast<int>(capture->positions.size())) {
        ViewError(v, i, "position", std::to_string(v.position),
                  "must index the capture's " + std::to_string(capture->positions.size()) + " positions");
      }
      if (seen_position[static_cast<size_t>(v.position)] >= 0) {
        ViewError(v, i, "position", std::to_string(v.position), "two target views for one position");
      }
      seen_position[static_cast<size_t>(v.position)] = static_cast<int>(i);
    }
    if (v.kind == ViewKind::kPosition && !capture) position_without_capture = true;
  }
  if (position_without_capture) {
    summary.degradations.push_back({DegradationCode::kPositionViewsAsIntrinsics,
                                    "position views without a capture manifest are used as intrinsics views"});
  }
  return out;
}

// Step 2: the views detection made usable and with enough corners, their
// corners in the pose's source frame (luminaire for positions, board for
// intrinsics views). summary.views gets one outcome per input view.
std::vector<ViewData> UsableViews(const std::vector<ViewObservations>& views, const CaptureManifest* capture,
                                  const acquisition::CalibrationBoard& board, const CalibrateOptions& options,
                                  CalibrateSummary& summary) {
  const auto& corners = board.corners_in_board();
  const Pose luminaire_from_board = capture ? capture->luminaire_from_board : Pose{};
  std::vector<ViewData> data;
  summary.views.resize(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    const ViewObservations& v = views[i];
    ViewOutcome& o = summary.views[i];
    o.image = v.image;
    o.kind = v.kind;
    o.position = v.position;
    o.corners = static_cast<int>(v.ids.size());
    if (!v.usable) {
      o.reason = v.reason.empty() ? "unusable (detection gave no reason)" : v.reason;
      o.drop = DropCode::kDetection;
      continue;
    }
    if (o.corners < options.min_corners_per_view) {
      o.reason = std::to_string(o.corners) + " corners < " + std::to_string(options.min_corners_per_view);
      o.drop = DropCode::kTooFewCorners;
      continue;
    }
    ViewData d;
    d.input = static_cast<int>(i);
    d.position = v.kind == ViewKind::kPosition && capture;
    if (d.position) {
      d.slot = v.position;
      d.nominal = capture->positions[static_cast<size_t>(v.position)].nominal_angles;
    }
    for (size_t k = 0; k < v.ids.size(); ++k) {
      const Eigen::Vector3d& b = corners[static_cast<size_t>(v.ids[k])];
      d.board_points.push_back(b);
      d.points.push_back(d.position ? luminaire_from_board * b : b);
      d.pixels.push_back(v.pixels[k]);
    }
    data.push_back(std::move(d));
  }
  return data;
}

// No view is left: the error lists why each was dropped.
[[noreturn]] void ThrowNoUsableView(size_t input_views, const CalibrateSummary& summary) {
  std::string reasons;
  for (const ViewOutcome& o : summary.views) {
    if (!o.used && !o.reason.empty() && reasons.size() < 300) reasons += (reasons.empty() ? "" : "; ") + o.image + ": " + o.reason;
  }
  throw Error({.field = "views", .value = std::to_string(input_views) + " views",
               .rule = "none is usable (" + reasons + ")"});
}



// Step 3: cv::calibrateCamera (k1 k2 p1 p2) on StartSample's views, from the
// nominal camera when there is a capture; if it fails (or is not asked for)
// with a capture, the nominal camera and solvePnP per view. Throws without a
// capture if the views do not constrain the camera.
InitialCamera StartCamera(const std::vector<ViewData>& data, const CaptureManifest* capture,
                          const CalibrateOptions& options, int width, int height, CalibrateSummary& summary) {
  InitialCamera out;
  const bool single = data.size() == 1;
  cv::Mat& k_cv = out.camera_matrix;
  cv::Mat& d_cv = out.distortion;
  k_cv = cv::Mat::eye(3, 3, CV_64F);
  d_cv = cv::Mat::zeros(1, 5, CV_64F);
  bool& guess = out.guess;
  if (capture) {
    const CameraIntrinsics& n = capture->nominal_camera;
    k_cv.at<double>(0, 0) = n.fx;
    k_cv.at<double>(1, 1) = n.fy;
    k_cv.at<double>(0, 2) = n.cx;
    k_cv.at<double>(1, 2) = n.cy;
    for (int i = 0; i < 4; ++i) d_cv.at<double>(0, i) = n.distortion[static_cast<size_t>(i)];
    guess = true;
  } else if (single) {
    // One view cannot start Zhang's method with a free principal point: a
    // 53 degree field of view and the image centre.
    k_cv.at<double>(0, 0) = k_cv.at<double>(1, 1) = std::max(width, height);
    k_cv.at<double>(0, 2) = (width - 1) / 2.0;
    k_cv.at<double>(1, 2) = (height - 1) / 2.0;
    guess = true;
  }
  std::vector<std::vector<cv::Point3f>> object(data.size());
  std::vector<std::vector<cv::Point2f>> image(data.size());
  for (size_t j = 0; j < data.size(); ++j) {
    for (size_t k = 0; k < data[j].pixels.size(); ++k) {
      const Eigen::Vector3d& b = data[j].board_points[k];
      object[j].emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(b.z()));
      image[j].emplace_back(static_cast<float>(data[j].pixels[k].x()), static_cast<float>(data[j].pixels[k].y()));
    }
  }
  std::vector<cv::Mat>& rvecs = out.rvecs;
  std::vector<cv::Mat>& tvecs = out.tvecs;
  std::string start_failure;
  bool started = false;
  if (options.use_calibrate_camera || !capture) {
    const int flags = cv::CALIB_FIX_K3 | (guess ? cv::CALIB_USE_INTRINSIC_GUESS : 0) |
                      (single ? cv::CALIB_FIX_PRINCIPAL_POINT : 0);
    const std::vector<size_t> sample = StartSample(data);
    std::vector<std::vector<cv::Point3f>> sample_object;
    std::vector<std::vector<cv::Point2f>> sample_image;
    for (size_t j : sample) {
      sample_object.push_back(object[j]);
      sample_image.push_back(image[j]);
    }
    try {
      std::vector<cv::Mat> sample_rvecs, sample_tvecs;
      const double rms =
          cv::calibrateCamera(sample_object, sample_image, cv::Size(width, height), k_cv, d_cv, sample_rvecs,
                              sample_tvecs, flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
      started = std::isfinite(rms) && cv::checkRange(k_cv) && cv::checkRange(d_cv) && k_cv.at<double>(0, 0) > 0 &&
                k_cv.at<double>(1, 1) > 0;
      if (started) {
        // The views left out of the sample get their pose from the camera
        // calibrateCamera found, one PnP each (linear in the views).
        rvecs.assign(data.size(), cv::Mat());
        tvecs.assign(data.size(), cv::Mat());
        for (size_t i = 0; i < sample.size(); ++i) {
          rvecs[sample[i]] = sample_rvecs[i];
          tvecs[sample[i]] = sample_tvecs[i];
        }
        for (size_t j = 0; j < data.size(); ++j) {
          if (!rvecs[j].empty()) continue;
          cv::solvePnP(object[j], image[j], k_cv, d_cv, rvecs[j], tvecs[j], false, cv::SOLVEPNP_IPPE);
          cv::solvePnPRefineLM(object[j], image[j], k_cv, d_cv, rvecs[j], tvecs[j]);
        }
      }
      for (size_t j = 0; started && j < rvecs.size(); ++j) started = cv::checkRange(rvecs[j]) && cv::checkRange(tvecs[j]);
      if (!started) start_failure = "cv::calibrateCamera gave a non-finite or negative camera";
    } catch (const cv::Exception& e) {
      start_failure = std::string("cv::calibrateCamera failed: ") + e.err;
    }
  } else {
    start_failure = "calibrateCamera not requested";
  }
  if (!started) {
    if (!capture) {
      throw Error({.field = "views", .value = std::to_string(data.size()) + " usable views",
                   .rule = start_failure + " (the views do not constrain the camera: add views at varied tilts)"});
    }
    const CameraIntrinsics& n = capture->nominal_camera;
    k_cv = (cv::Mat_<double>(3, 3) << n.fx, 0, n.cx, 0, n.fy, n.cy, 0, 0, 1);
    d_cv = cv::Mat::zeros(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) d_cv.at<double>(0, i) = n.distortion[static_cast<size_t>(i)];
    rvecs.assign(data.size(), cv::Mat());
    tvecs.assign(data.size(), cv::Mat());
    for (size_t j = 0; j < data.size(); ++j) {
      cv::Mat rv, tv;
      cv::solvePnP(object[j], image[j], k_cv, d_cv, rv, tv, false, cv::SOLVEPNP_IPPE);
      rvecs[j] = rv;
      tvecs[j] = tv;
    }
    if (options.use_calibrate_camera) {
      summary.degradations.push_back(
          {DegradationCode::kNominalStart, start_failure + "; started from the nominal camera and solvePnP"});
    }
  }
  return out;
}

// Step 4: the starting parameters for the solver. Views whose board is
// tilted past max_view_tilt_deg are dropped from `data` (their outcome says
// so); a position's pose is camera_from_luminaire, an intrinsics view's
// camera_from_board. With one view left the principal point is held, at the
// image centre unless the nominal camera started it. Sets `fix_pp`.
Params StartParams(const InitialCamera& start, const CaptureManifest* capture, const CalibrateOptions& options,
                   int width, int height, std::vector<ViewData>& data, bool& fix_pp, CalibrateSummary& summary) {
  Params init;
  const cv::Mat& k_cv = start.camera_matrix;
  const cv::Mat& d_cv = start.distortion;
  init.intrinsics = {k_cv.at<double>(0, 0), k_cv.at<double>(1, 1), k_cv.at<double>(0, 2), k_cv.at<double>(1, 2)};
  for (int i = 0; i < 5; ++i) init.distortion[static_cast<size_t>(i)] = d_cv.at<double>(0, i);
  init.distortion[4] = 0;  // k3 was held; the ladder frees it
  const Pose luminaire_from_board = capture ? capture->luminaire_from_board : Pose{};
  const Pose board_from_luminaire = luminaire_from_board.Inverse();
  std::vector<ViewData> kept;
  for (size_t j = 0; j < data.size(); ++j) {
    cv::Mat rv, tv;
    start.rvecs[j].convertTo(rv, CV_64F);
    start.tvecs[j].convertTo(tv, CV_64F);
    const Pose camera_from_board = Pose::FromRvecTvec({rv.at<double>(0), rv.at<double>(1), rv.at<double>(2)},
                                                      {tv.at<double>(0), tv.at<double>(1), tv.at<double>(2)});
    ViewOutcome& o = summary.views[static_cast<size_t>(data[j].input)];
    o.tilt_deg = std::acos(std::min(1.0, std::abs(camera_from_board.rotation(2, 2)))) * kRadToDeg;
    if (!(o.tilt_deg <= options.max_view_tilt_deg)) {
      o.reason = "grazing: board tilt " + Fixed(o.tilt_deg, 1) + " deg > " + Fixed(options.max_view_tilt_deg, 1);
      o.drop = DropCode::kGrazing;
      continue;
    }
    init.pose.push_back(PoseArray(data[j].position ? camera_from_board * board_from_luminaire : camera_from_board));
    kept.push_back(std::move(data[j]));
  }
  data = std::move(kept);
  fix_pp = data.size() == 1;
  if (fix_pp) {
    summary.degradations.push_back({DegradationCode::kSingleView,
                                    "a single view: principal point held at (" + Fixed(init.intrinsics[2], 2) + ", " +
                                        Fixed(init.intrinsics[3], 2) + ") px, the " +
                                        (capture ? "nominal camera's" : "image centre") +
                                        "; the ladder is scored on training RMS"});
    if (!capture || !start.guess) {
      init.intrinsics[2] = (width - 1) / 2.0;
      init.intrinsics[3] = (height - 1) / 2.0;
    }
  }
  return init;
}

}  // namespace nfp::calibration::internal
