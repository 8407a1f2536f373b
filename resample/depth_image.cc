// The frames depth-aware resampling keeps for its sweep, in IEEE 754
// binary16 (internal.h DepthImage): half the bytes of a RadianceImage's
// float32, the part of resampling's memory that grows with the positions.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "nfp/core/error.h"
#include "resample/internal.h"

namespace nfp::resample::internal {
namespace {

// The largest magnitude stored, 2^15, below binary16's largest finite value
// (65504): a power-of-two scale maps each image's largest finite value
// under it, so no finite value becomes infinite.
constexpr int kTopExponent = 15;

// The power of two s with max |x| / s < 2^kTopExponent over the finite x (1 if none).
float PowerOfTwoScale(const std::vector<float>& values) {
  float top = 0;
  for (float x : values) {
    if (std::isfinite(x)) top = std::max(top, std::abs(x));
  }
  if (top == 0) return 1.0f;
  int e = 0;
  std::frexp(top, &e);  // top < 2^e
  return std::ldexp(1.0f, e - kTopExponent);
}

std::vector<uint16_t> Encode(const std::vector<float>& values, float scale) {
  std::vector<uint16_t> out(values.size());
  // Dividing by a power of two is exact (the scale keeps the quotient in
  // float's normal range for any value binary16 resolves).
  for (size_t i = 0; i < values.size(); ++i) out[i] = FloatToHalf(values[i] / scale);
  return out;
}

}  // namespace

uint16_t FloatToHalf(float value) {
  uint32_t x;
  std::memcpy(&x, &value, sizeof x);
  const uint16_t sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  const uint32_t magnitude = x & 0x7fffffffu;
  if (magnitude > 0x7f800000u) return sign | 0x7e00u;      // NaN (quiet)
  if (magnitude >= 0x47800000u) return sign | 0x7c00u;     // 2^16 and up, infinity: infinite
  if (magnitude < 0x38800000u) {                           // below 2^-14: a subnormal half
    // Exact in float (a power-of-two product); nearbyint rounds to nearest even.
    const float units = std::nearbyint(std::abs(value) * 16777216.0f);  // in 2^-24
    return sign | static_cast<uint16_t>(units);
  }
  // Rebias the exponent (127 -> 15), drop 13 mantissa bits rounding to
  // nearest even; a carry out of the mantissa moves to the next exponent
  // (and past 65504 to infinity), as rounding should.
  uint32_t h = (magnitude - 0x38000000u) >> 13;
  const uint32_t rest = magnitude & 0x1fffu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;
  return sign | static_cast<uint16_t>(h);
}

DepthImage::DepthImage(const RadianceImage& image)
    : width(image.width),
      height(image.height),
      channels(image.channels),
      x0(image.x0),
      y0(image.y0),
      frame_width(image.frame_width),
      frame_height(image.frame_height),
      radiance_scale_(PowerOfTwoScale(image.radiance)),
      variance_scale_(PowerOfTwoScale(image.variance)),
      radiance_(Encode(image.radiance, radiance_scale_)),
      variance_(Encode(image.variance, variance_scale_)) {
  NFP_CHECK(image.radiance.size() == static_cast<size_t>(width) * height * channels &&
            image.variance.size() == image.radiance.size());
}

bool Bilinear(const DepthImage& image, const Eigen::Vector2d& px, float* value, float* variance) {
  // Bilinear(const RadianceImage&, ...)'s arithmetic on the decoded values.
  const int w = image.FrameWidth(), h = image.FrameHeight();
  const int x0 = std::clamp(static_cast<int>(std::floor(px.x())), 0, std::max(w - 2, 0));
  const int y0 = std::clamp(static_cast<int>(std::floor(px.y())), 0, std::max(h - 2, 0));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  NFP_CHECK(w < 2 || h < 2 || image.WindowHolds(x0, y0));
  const double fx = std::clamp(px.x() - x0, 0.0, 1.0), fy = std::clamp(px.y() - y0, 0.0, 1.0);
  const double wts[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  const int xs[4] = {x0, x1, x0, x1}, ys[4] = {y0, y0, y1, y1};
  for (int c = 0; c < image.channels; ++c) {
    double v = 0, var = 0;
    for (int i = 0; i < 4; ++i) {
      const size_t o = image.FrameOffset(c, xs[i], ys[i]);
      const float r = image.Radiance(o);
      if (std::isnan(r)) return false;
      v += wts[i] * r;
      if (variance) var += wts[i] * wts[i] * image.Variance(o);
    }
    value[c] = static_cast<float>(v);
    if (variance) variance[c] = static_cast<float>(var);
  }
  return true;
}

}  // namespace nfp::resample::internal
