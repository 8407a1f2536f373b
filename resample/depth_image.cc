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
  return BilinearLookup(image, px, [&](size_t o) { return image.Radiance(o); },
                        [&](size_t o) { return image.Variance(o); }, value, variance);
}

}  // namespace nfp::resample::internal
