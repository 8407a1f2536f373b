// render.h's pictures (PNG, EXR, comparisons) and command-line values; the
// views themselves are in view.cc.
#include "nfp/render/render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "nfp/acquisition/sensor.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"
#include "nfp/io/yaml.h"

namespace nfp::render {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxImageSide_px = 16384;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

CameraIntrinsics ReadCameraIntrinsicsFile(const fs::path& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  if (root.Has("camera")) return acquisition::ParseCameraIntrinsics(root.Map("camera"));
  if (!root.Has("camera_matrix")) {
    root.Fail("camera_matrix", "a camera file needs camera_matrix and distortion_coefficients (OpenCV layout) or a camera section");
  }
  CameraIntrinsics c;
  c.width_px = root.Integer("image_width", 1, kMaxImageSide_px);
  c.height_px = root.Integer("image_height", 1, kMaxImageSide_px);
  const io::YamlMap km = root.Map("camera_matrix");
  km.Integer("rows", 3, 3);
  km.Integer("cols", 3, 3);
  const std::vector<double> k = km.Numbers("data", 9);
  if (!(k[0] > 0 && k[4] > 0) || k[1] != 0 || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1) {
    root.Fail("camera_matrix", "must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  c.fx = k[0];
  c.cx = k[2];
  c.fy = k[4];
  c.cy = k[5];
  if (root.Has("distortion_coefficients")) {
    const io::YamlMap dm = root.Map("distortion_coefficients");
    const std::vector<double> d = dm.Numbers("data");
    if (d.size() != 4 && d.size() != 5 && d.size() != 8 && d.size() != 12) {
      dm.Fail("data", "must have 4, 5, 8 or 12 coefficients (OpenCV order), not " + std::to_string(d.size()));
    }
    std::copy(d.begin(), d.end(), c.distortion.begin());
  }
  // The lens model must invert over the whole image, as ParseCameraIntrinsics demands.
  const double w = c.width_px - 0.5, h = c.height_px - 0.5;
  for (const Eigen::Vector2d& pixel : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w, -0.5),
                                       Eigen::Vector2d(-0.5, h), Eigen::Vector2d(w, h)}) {
    try {
      c.Unproject(pixel);
    } catch (const Error& e) {
      root.Fail("distortion_coefficients", "cannot be inverted over the image: " + e.info().value);
    }
  }
  return c;
}

namespace {

void CheckSameShape(const View& a, const View& b) {
  if (a.width() != b.width() || a.height() != b.height() || a.channels() != b.channels()) {
    throw Error({.field = "views",
                 .value = std::to_string(a.width()) + "x" + std::to_string(a.height()) + "x" + std::to_string(a.channels()) +
                          " vs " + std::to_string(b.width()) + "x" + std::to_string(b.height()) + "x" +
                          std::to_string(b.channels()),
                 .rule = "views to compare must have the same size and channels"});
  }
}

}  // namespace

Rgb8Image FalseColourDifference(const View& a, const View& b, double scale) {
  CheckSameShape(a, b);
  if (!(std::isfinite(scale) && scale > 0.0)) {
    throw Error({.field = "difference_scale", .value = std::to_string(scale), .rule = "must be positive and finite"});
  }
  const int channels = a.channels();
  cv::Mat grey(a.height(), a.width(), CV_8UC1);
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const size_t p = static_cast<size_t>(y) * a.width() + x;
      const double d = std::abs(DisplayLuminance(&a.radiance.data[p * channels], channels) -
                                DisplayLuminance(&b.radiance.data[p * channels], channels));
      grey.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(255.0 * std::clamp(d / scale, 0.0, 1.0)));
    }
  cv::Mat bgr;
  cv::applyColorMap(grey, bgr, cv::COLORMAP_INFERNO);
  Rgb8Image out{a.width(), a.height(), {}};
  out.rgb.resize(static_cast<size_t>(out.width) * out.height * 3);
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const size_t p = static_cast<size_t>(y) * a.width() + x;
      if (a.coverage[p] == 0.0f && b.coverage[p] == 0.0f) continue;  // black: neither view sees a patch
      const cv::Vec3b v = bgr.at<cv::Vec3b>(y, x);
      out.rgb[3 * p + 0] = v[2];
      out.rgb[3 * p + 1] = v[1];
      out.rgb[3 * p + 2] = v[0];
    }
  return out;
}

void WritePng8(const fs::path& path, const Rgb8Image& image) {
  if (image.width < 1 || image.height < 1 || image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw Error({.file = path.string(), .rule = "image is empty or its size does not match its pixels"});
  }
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", bgr, bytes);
  } catch (const cv::Exception& e) {
    throw Error({.file = path.string(), .rule = std::string("OpenCV PNG encoding failed: ") + e.what()});
  }
  if (!ok) throw Error({.file = path.string(), .rule = "OpenCV PNG encoding failed"});
  WriteFileAtomic(path, std::span<const char>(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

double WriteView(const fs::path& path, const View& view, double exposure) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".exr") {
    io::WriteImage(path, view.radiance.data.data(), view.width(), view.height(), view.channels(), false);
    return 0.0;
  }
  if (ext == ".png") {
    const double used = exposure > 0.0 ? exposure : AutoExposure(view);
    WritePng8(path, ToneMap(view, used));
    return used;
  }
  throw Error({.file = path.string(), .value = ext, .rule = "unknown image format: use .png (8-bit sRGB) or .exr (float)"});
}

Comparison MakeComparison(const View& truth, const View& compressed, const ComparisonOptions& options) {
  CheckSameShape(truth, compressed);
  if (options.gap_px < 0 || options.gap_px > 256) {
    throw Error({.field = "gap_px", .value = std::to_string(options.gap_px), .rule = "must be in [0, 256]"});
  }
  Comparison out;
  out.exposure = options.exposure > 0.0 ? options.exposure : AutoExposure(truth, options.percentile);
  const int channels = truth.channels();
  double sum_d2 = 0.0, sum_t2 = 0.0;
  size_t n = 0;
  for (size_t p = 0; p < truth.coverage.size(); ++p) {
    const float* a = &truth.radiance.data[p * channels];
    const float* b = &compressed.radiance.data[p * channels];
    out.max_abs_difference = std::max(out.max_abs_difference,
                                      std::abs(DisplayLuminance(a, channels) - DisplayLuminance(b, channels)));
    if (truth.coverage[p] == 0.0f && compressed.coverage[p] == 0.0f) continue;
    for (int c = 0; c < channels; ++c) {
      sum_d2 += (double{a[c]} - b[c]) * (double{a[c]} - b[c]);
      sum_t2 += double{a[c]} * a[c];
    }
    n += channels;
  }
  out.rms_difference = n ? std::sqrt(sum_d2 / static_cast<double>(n)) : 0.0;
  out.rms_truth = n ? std::sqrt(sum_t2 / static_cast<double>(n)) : 0.0;
  out.difference_scale = options.difference_scale > 0.0 ? options.difference_scale
                         : out.max_abs_difference > 0.0 ? out.max_abs_difference
                                                        : 1.0;
  const Rgb8Image panels[3] = {ToneMap(truth, out.exposure), ToneMap(compressed, out.exposure),
                               FalseColourDifference(truth, compressed, out.difference_scale)};
  const int w = truth.width(), h = truth.height(), gap = options.gap_px;
  out.picture.width = 3 * w + 2 * gap;
  out.picture.height = h;
  out.picture.rgb.assign(static_cast<size_t>(out.picture.width) * h * 3, 0);
  for (int k = 0; k < 3; ++k)
    for (int y = 0; y < h; ++y)
      std::copy_n(&panels[k].rgb[static_cast<size_t>(y) * w * 3], static_cast<size_t>(w) * 3,
                  &out.picture.rgb[(static_cast<size_t>(y) * out.picture.width + k * (w + gap)) * 3]);
  if (options.labels) {
    char scale[64];
    std::snprintf(scale, sizeof scale, "|dY| <= %.4g ", out.difference_scale);
    const std::string names[3] = {"truth", "compressed", scale + options.units};
    cv::Mat canvas(out.picture.height, out.picture.width, CV_8UC3, out.picture.rgb.data());
    // Scaled to the panel so that the longest label fits in its width.
    const double font_scale = std::clamp(w / 400.0, 0.3, 1.5);
    const int thickness = std::max(1, static_cast<int>(std::lround(font_scale * 1.5)));
    for (int k = 0; k < 3; ++k) {
      int baseline = 0;
      const cv::Size size = cv::getTextSize(names[k], cv::FONT_HERSHEY_SIMPLEX, font_scale, thickness, &baseline);
      cv::putText(canvas, names[k], cv::Point(k * (w + gap) + 4, 4 + size.height), cv::FONT_HERSHEY_SIMPLEX, font_scale,
                  cv::Scalar(255, 255, 255), thickness, cv::LINE_AA);
    }
  }
  return out;
}

}  // namespace nfp::render

namespace nfp::render {
namespace {

std::vector<double> ParseNumbers(const std::string& text, const std::string& field, size_t count,
                                 const std::string& form) {
  std::vector<double> values;
  size_t begin = 0;
  while (true) {
    const size_t end = text.find(',', begin);
    const std::string item = text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    // Trailing blanks are allowed; anything else after the number is not.
    if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(x)) {
      throw Error({.field = field, .value = text, .rule = "must be " + form + " (finite numbers separated by commas)"});
    }
    values.push_back(x);
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  if (values.size() != count) {
    throw Error({.field = field, .value = text,
                 .rule = "must be " + form + ": " + std::to_string(count) + " numbers, not " + std::to_string(values.size())});
  }
  return values;
}

}  // namespace

Eigen::Vector3d ParseVector3(const std::string& text, const std::string& field) {
  const std::vector<double> v = ParseNumbers(text, field, 3, "X,Y,Z");
  return {v[0], v[1], v[2]};
}

std::array<int, 2> ParseImageSize(const std::string& text, const std::string& field) {
  const size_t x = text.find_first_of("xX");
  auto side = [&](const std::string& s) {
    size_t used = 0;
    long value = 0;
    try {
      value = std::stol(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || value < 1 || value > kMaxImageSide_px) {
      throw Error({.field = field, .value = text, .rule = "must be WxH with each side an integer in [1, 16384]"});
    }
    return static_cast<int>(value);
  };
  if (x == std::string::npos) {
    throw Error({.field = field, .value = text, .rule = "must be WxH with each side an integer in [1, 16384]"});
  }
  return {side(text.substr(0, x)), side(text.substr(x + 1))};
}

Pose ParseRvecTvec(const std::string& text, const std::string& field) {
  const std::vector<double> v = ParseNumbers(text, field, 6, "rx,ry,rz,tx,ty,tz");
  const Eigen::Vector3d rvec(v[0], v[1], v[2]), tvec(v[3], v[4], v[5]);
  // The limits of acquisition::ParsePose: one turn, one kilometre.
  constexpr double kMaxTranslation_m = 1000.0;
  if (rvec.norm() > 2 * std::numbers::pi) {
    throw Error({.field = field, .value = text, .rule = "the rotation vector's length must be at most 2 pi radians"});
  }
  if (tvec.norm() > kMaxTranslation_m) {
    throw Error({.field = field, .value = text, .rule = "the translation must be within 1 km"});
  }
  return Pose::FromRvecTvec(rvec, tvec);
}

}  // namespace nfp::render
