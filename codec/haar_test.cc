#include "nfp/codec/internal/haar.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nfp/core/synthetic.h"

namespace nfp::codec {
namespace {

// Float storage between steps: each of at most 12 steps rounds once, so
// perfect reconstruction holds to a few float ulps of the data's scale.
constexpr double kRoundTripRelTolerance = 2e-6;  // worst case, relative to max |x|

double SumOfSquares(std::span<const float> x) {
  double s = 0;
  for (float v : x) s += double{v} * v;
  return s;
}

class HaarRoundTrip : public testing::TestWithParam<GridShape> {};

TEST_P(HaarRoundTrip, PerfectReconstructionAndParseval) {
  const GridShape shape = GetParam();
  const LightField field = RandomLightField(shape, 1, 42, -1.0f, 1.0f);
  std::vector<float> data(field.data());
  ForwardHaar(shape, data);
  // Orthonormal: energy is preserved (Parseval), in double to 1e-6 relative.
  const double energy = SumOfSquares(field.data());
  EXPECT_NEAR(SumOfSquares(data), energy, 1e-6 * energy);
  // The root is the overall smooth coefficient: sum / sqrt(N).
  double sum = 0;
  for (float v : field.data()) sum += v;
  EXPECT_NEAR(data[0], sum / std::sqrt(double(shape.samples())), 1e-5 * std::sqrt(double(shape.samples())));
  InverseHaar(shape, data);
  double worst = 0;
  for (size_t i = 0; i < data.size(); ++i) worst = std::max(worst, std::abs(double{data[i]} - field.data()[i]));
  EXPECT_LE(worst, kRoundTripRelTolerance);
}

std::string ShapeName(const testing::TestParamInfo<GridShape>& info) {
  return "s" + info.param.ToString();
}

INSTANTIATE_TEST_SUITE_P(Shapes, HaarRoundTrip,
                         testing::Values(GridShape{{1, 1, 1, 1}}, GridShape{{2, 1, 1, 1}},
                                         GridShape{{2, 2, 2, 2}}, GridShape{{4, 4, 4, 4}},
                                         GridShape{{8, 4, 2, 1}}, GridShape{{1, 2, 4, 8}},
                                         GridShape{{16, 16, 4, 4}}, GridShape{{2, 32, 1, 8}},
                                         GridShape{{32, 32, 32, 32}}, GridShape{{64, 64, 64, 64}},
                                         GridShape{{64, 1, 1, 1}}),
                         ShapeName);

TEST(Haar, OneHotSampleSpreadsOverItsAncestors) {
  const GridShape shape{{8, 8, 8, 8}};
  std::vector<float> data(shape.samples(), 0.0f);
  data[shape.Index(3, 5, 6, 1)] = 1.0f;
  ForwardHaar(shape, data);
  int nonzero = 0;
  for (float v : data) nonzero += (v != 0.0f);
  // One smooth root plus 15 details on each of the 3 levels.
  EXPECT_EQ(nonzero, 1 + 15 * 3);
  EXPECT_NEAR(SumOfSquares(data), 1.0, 1e-6);
}

TEST(HaarLevels, UnequalAxesStopAtSizeOne) {
  const HaarLevels levels(GridShape{{8, 2, 1, 4}});
  ASSERT_EQ(levels.levels(), 3);
  EXPECT_EQ(levels.active(0), 0b0001);  // only u has three halvings
  EXPECT_EQ(levels.active(1), 0b1001);  // u and lambda
  EXPECT_EQ(levels.active(2), 0b1011);  // u, v and lambda; kappa never
  EXPECT_EQ(levels.count(2, 0), 4);
  EXPECT_EQ(levels.count(2, 1), 1);
  EXPECT_DOUBLE_EQ(levels.basis_scale(0), 1.0 / std::sqrt(64.0));
  EXPECT_DOUBLE_EQ(levels.basis_scale(2), 1.0 / std::sqrt(8.0));
}

}  // namespace
}  // namespace nfp::codec
