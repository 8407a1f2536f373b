#include "nfp/core/patch.h"

#include <gtest/gtest.h>

#include <numbers>

#include "nfp/core/error.h"

namespace nfp {
namespace {

TEST(Patch, BitangentCompletesARightHandedFrame) {
  Patch p;
  EXPECT_TRUE(p.bitangent().isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_NO_THROW(ValidatePatch(p));
  p.tangent = Eigen::Vector3d(1, 1, 0);
  EXPECT_THROW(ValidatePatch(p), Error);
}

TEST(Patch, NusseltRoundTrip) {
  Patch p;
  const Eigen::Vector3d d = DirectionAt(p, 0.75, 0.5);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  EXPECT_NEAR(d.dot(p.tangent), 0.5, 1e-12);
  EXPECT_NEAR(CosThetaAt(0.75, 0.5), std::sqrt(0.75), 1e-12);
  EXPECT_EQ(CosThetaAt(0.0, 0.0), 0.0);  // a corner lies outside the disk
}

TEST(Patch, DiskCoverageOfTheWholeSquareIsPiOverFour) {
  EXPECT_NEAR(DiskCoverage(0, 1, 0, 1, 400), std::numbers::pi / 4, 1e-4);
}

// A Lambertian patch of luminance L emits pi W H L (the closed form): in
// Nusselt coordinates L fills the disk, pi / 4 of [0, 1]^2, so the mean of L
// over [0, 1]^4 is L pi / 4.
TEST(Patch, FluxOfALambertianPatchIsPiTimesAreaTimesLuminance) {
  Patch p;
  p.width_m = 0.5;
  p.height_m = 0.2;
  const double luminance = 1000.0;
  const double mean = luminance * std::numbers::pi / 4;
  // Rounding only: a few ulps of the product.
  constexpr double kRoundingTolerance = 1e-12;
  EXPECT_NEAR(p.FluxFromMean(mean), std::numbers::pi * 0.1 * luminance, kRoundingTolerance * luminance);
  EXPECT_EQ(p.FluxFromSum(mean * 16, 16.0), p.FluxFromMean(mean * 16) / 16.0);
}

}  // namespace
}  // namespace nfp
