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

}  // namespace
}  // namespace nfp
