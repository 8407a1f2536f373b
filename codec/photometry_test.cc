#include "nfp/codec/photometry.h"

#include <gtest/gtest.h>

#include <numbers>

#include "nfp/core/synthetic.h"

namespace nfp::codec {
namespace {

// Sums in double over at most 2^24 float samples: relative agreement to 1e-6.
constexpr double kSumRelTolerance = 1e-6;

TEST(Photometry, FluxFromTheRootEqualsTheDenseIntegral) {
  const GridShape shape{{16, 8, 16, 16}};
  const LightField field = BaffledLampLightField(shape, 3);
  EncodeOptions options;
  options.patch = BaffledLampPatch();
  options.budget = Budget::RelativeRms(0.1);
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  const LightField decoded = c.Decode();
  const Flux flux = TotalFlux(c);
  double y_sum = 0;
  for (int ch = 0; ch < 3; ++ch) {
    double sum = 0;
    for (float x : decoded.channel(ch)) sum += x;
    const double expected = 4.0 * options.patch.area_m2() * sum / static_cast<double>(shape.samples());
    EXPECT_NEAR(flux.per_channel[ch], expected, kSumRelTolerance * expected);
    y_sum += kLuminanceWeights[ch] * expected;
  }
  EXPECT_NEAR(flux.luminous_lm, y_sum, kSumRelTolerance * y_sum);
}

TEST(Photometry, LambertianPanelFluxIsPiLA) {
  // Cell averages over the disk use 64 x 64 stratified coverage: at 32
  // directions per axis that integrates the disk to about 1e-4.
  constexpr double kDiskQuadratureRelTolerance = 5e-4;
  const double luminance = 1000.0;
  const LightField field = LambertianPanelLightField(GridShape{{4, 4, 32, 32}}, 1, luminance);
  EncodeOptions options;
  options.patch.width_m = 0.5;
  options.patch.height_m = 0.2;
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  const double expected = std::numbers::pi * luminance * 0.5 * 0.2;
  EXPECT_NEAR(TotalFlux(c).luminous_lm, expected, kDiskQuadratureRelTolerance * expected);
}

TEST(Photometry, SpatialMeanAndIntensityMatchTheDenseField) {
  const GridShape shape{{8, 16, 16, 8}};
  const LightField field = BaffledLampLightField(shape, 3);
  for (ColourMode mode : {ColourMode::kSeparate, ColourMode::kJoint, ColourMode::kLumaOpponent,
                          ColourMode::kJointOpponent}) {
    EncodeOptions options;
    options.patch = BaffledLampPatch();
    options.colour = mode;
    options.budget = Budget::KeepCount(4000);
    const CompressedLightField c = CompressedLightField::Encode(field, options);
    const LightField decoded = c.Decode();
    const Image mean = SpatialMean(c);
    const Image intensity = FarFieldIntensity(c);
    ASSERT_EQ(mean.width, shape.nk());
    ASSERT_EQ(mean.height, shape.nl());
    double scale = 0;
    for (float x : field.data()) scale = std::max(scale, double(x));
    for (int l = 0; l < shape.nl(); ++l)
      for (int k = 0; k < shape.nk(); ++k)
        for (int ch = 0; ch < 3; ++ch) {
          double sum = 0;
          for (int v = 0; v < shape.nv(); ++v)
            for (int u = 0; u < shape.nu(); ++u) sum += decoded.at(u, v, k, l, ch);
          const double expected = sum / (shape.nu() * shape.nv());
          ASSERT_NEAR(mean.at(k, l, ch), expected, 2e-6 * scale) << ColourModeName(mode);
          const double cos_theta = CosThetaAt((k + 0.5) / shape.nk(), (l + 0.5) / shape.nl());
          ASSERT_NEAR(intensity.at(k, l, ch), options.patch.area_m2() * cos_theta * expected,
                      2e-6 * scale * options.patch.area_m2());
        }
  }
}

}  // namespace
}  // namespace nfp::codec
