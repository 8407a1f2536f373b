// The depth sweep's binary16 frames (internal.h DepthImage): the conversion
// against the IEEE 754 definition, and the stored values' rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "resample/internal.h"

namespace nfp::resample::internal {
namespace {

// binary16 by its definition (IEEE 754-2008, 3.6): sign, 5 exponent bits
// biased by 15, 10 fraction bits; exponent 0 subnormal, 31 infinity or NaN.
double HalfByDefinition(uint16_t h) {
  const int sign = h >> 15, exponent = (h >> 10) & 0x1f, fraction = h & 0x3ff;
  double magnitude;
  if (exponent == 0) magnitude = std::ldexp(fraction / 1024.0, -14);
  else if (exponent == 31) magnitude = fraction == 0 ? std::numeric_limits<double>::infinity() : std::nan("");
  else magnitude = std::ldexp(1.0 + fraction / 1024.0, exponent - 15);
  return sign ? -magnitude : magnitude;
}

TEST(DepthImage, HalfToFloatIsTheDefinitionForEveryHalf) {
  for (uint32_t h = 0; h <= 0xffff; ++h) {
    const double want = HalfByDefinition(static_cast<uint16_t>(h));
    const float got = HalfToFloat(static_cast<uint16_t>(h));
    if (std::isnan(want)) {
      EXPECT_TRUE(std::isnan(got)) << h;
    } else {
      ASSERT_EQ(static_cast<double>(got), want) << h;
      ASSERT_EQ(std::signbit(got), (h & 0x8000) != 0) << h;  // -0 stays -0
    }
  }
}

TEST(DepthImage, FloatToHalfRoundTripsEveryHalf) {
  for (uint32_t h = 0; h <= 0xffff; ++h) {
    const float x = HalfToFloat(static_cast<uint16_t>(h));
    if (std::isnan(x)) {
      EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(x)))) << h;
    } else {
      ASSERT_EQ(FloatToHalf(x), h) << h;
    }
  }
}

TEST(DepthImage, FloatToHalfRoundsToNearestEven) {
  // Every pair of neighbouring finite positive halves: just below their
  // midpoint goes down, just above goes up, the midpoint itself to the even one.
  for (uint32_t h = 0; h < 0x7bff; ++h) {
    const double lo = HalfByDefinition(static_cast<uint16_t>(h)), hi = HalfByDefinition(static_cast<uint16_t>(h + 1));
    const float mid = static_cast<float>(0.5 * (lo + hi));  // exact: 12 significant bits at most
    ASSERT_EQ(static_cast<double>(mid), 0.5 * (lo + hi));
    ASSERT_EQ(FloatToHalf(std::nextafter(mid, 0.0f)), h) << h;
    ASSERT_EQ(FloatToHalf(std::nextafter(mid, 1e9f)), h + 1) << h;
    ASSERT_EQ(FloatToHalf(mid), (h & 1) ? h + 1 : h) << h;
    ASSERT_EQ(FloatToHalf(-mid), 0x8000u | ((h & 1) ? h + 1 : h)) << h;
  }
  // Past the largest half (65504) by less than half its step: 65504; by half or more: infinite.
  EXPECT_EQ(FloatToHalf(65519.99f), 0x7bffu);
  EXPECT_EQ(FloatToHalf(65520.0f), 0x7c00u);
  EXPECT_EQ(FloatToHalf(1e30f), 0x7c00u);
  EXPECT_EQ(FloatToHalf(-std::numeric_limits<float>::infinity()), 0xfc00u);
  EXPECT_EQ(FloatToHalf(1e-30f), 0u);  // far below the smallest subnormal (2^-24)
}

RadianceImage WideRangeImage() {
  RadianceImage image;
  image.width = 40;
  image.height = 30;
  image.channels = 3;
  image.x0 = 5;
  image.y0 = 7;
  image.frame_width = 320;
  image.frame_height = 240;
  const size_t n = static_cast<size_t>(image.width) * image.height * image.channels;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> decades(-2.0, 6.0);  // 1e-2 to 1e6: a lamp and its dark housing
  for (size_t i = 0; i < n; ++i) {
    const float r = static_cast<float>(std::pow(10.0, decades(random)));
    image.radiance.push_back(i % 17 == 0 ? -r : r);  // dark-subtracted noise goes negative
    image.variance.push_back(static_cast<float>(1e-2 * r + 1e-4));
  }
  image.radiance[11] = std::numeric_limits<float>::quiet_NaN();  // no usable exposure
  image.variance[11] = std::numeric_limits<float>::infinity();
  return image;
}

TEST(DepthImage, KeepsEveryValueToElevenBitsAndNaNAndInfinity) {
  const RadianceImage image = WideRangeImage();
  const DepthImage half(image);
  EXPECT_EQ(half.bytes(), image.radiance.size() * 2 * sizeof(uint16_t));  // half a RadianceImage's floats
  EXPECT_EQ(half.FrameWidth(), 320);
  EXPECT_EQ(half.FrameOffset(1, 5, 7), image.FrameOffset(1, 5, 7));
  // binary16's rounding: at most half a unit in the 11th significant bit,
  // 2^-11 relative, for every value in binary16's normal range under the
  // image's scale: 2^-28 of its largest and up (all of these: 1e-8 of it).
  constexpr double kHalfRounding = 0.00048828125;  // 2^-11
  for (size_t o = 0; o < image.radiance.size(); ++o) {
    if (o == 11) {
      EXPECT_TRUE(std::isnan(half.Radiance(o)));
      EXPECT_TRUE(std::isinf(half.Variance(o)));
      continue;
    }
    ASSERT_LE(std::abs(half.Radiance(o) - image.radiance[o]), kHalfRounding * std::abs(image.radiance[o])) << o;
    ASSERT_LE(std::abs(half.Variance(o) - image.variance[o]), kHalfRounding * image.variance[o]) << o;
  }
}

TEST(DepthImage, BilinearIsTheFloatLookupOfTheStoredValues) {
  const RadianceImage image = WideRangeImage();
  const DepthImage half(image);
  RadianceImage decoded = image;  // the stored values, as floats
  for (size_t o = 0; o < image.radiance.size(); ++o) {
    decoded.radiance[o] = half.Radiance(o);
    decoded.variance[o] = half.Variance(o);
  }
  std::mt19937 random(3);
  std::uniform_real_distribution<double> x(5.0, 5.0 + 38.9), y(7.0, 7.0 + 28.9);
  int compared = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector2d px(x(random), y(random));
    float a[3], av[3], b[3], bv[3];
    const bool ok = Bilinear(decoded, px, a, av);
    ASSERT_EQ(Bilinear(half, px, b, bv), ok);
    if (!ok) continue;
    ++compared;
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(a[c], b[c]);
      ASSERT_EQ(av[c], bv[c]);
    }
  }
  EXPECT_GT(compared, 1900);  // only lookups touching the one NaN pixel fail
}

}  // namespace
}  // namespace nfp::resample::internal
