#include "nfp/pipeline/error_budget.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nfp/core/error.h"

namespace nfp::pipeline {
namespace {

// Sums over a few thousand floats: float rounding of the stored values.
constexpr double kFloatSumTolerance = 1e-5;

LightField RandomField(const GridShape& shape, int channels, uint32_t seed) {
  LightField f(shape, channels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(0.0f, 10.0f);
  for (float& x : f.data()) x = d(rng);
  return f;
}

TEST(ErrorBudget, AutoCompressionIsAThird) {
  // Issue 6, item 4: 1.05^2 - 1 = 0.1025, sqrt = 0.3202.
  EXPECT_NEAR(AutoCompressionRms(1.0, 0.05), std::sqrt(0.1025), 1e-15);
  // Added in quadrature it raises the total by exactly the fraction.
  const double m = 3.7, c = AutoCompressionRms(m, 0.05);
  EXPECT_NEAR(Quadrature({m, c}), 1.05 * m, 1e-12);
  EXPECT_DOUBLE_EQ(Quadrature({3, 4}), 5);
}

TEST(ErrorBudget, RmsOfVariance) {
  LightField v(GridShape{{2, 2, 2, 2}}, 1);
  for (size_t i = 0; i < v.data().size(); ++i) v.data()[i] = i < 8 ? 4.0f : 0.0f;
  EXPECT_DOUBLE_EQ(RmsOfVariance(v), std::sqrt(2.0));
}

TEST(ErrorBudget, TruthOnGridAveragesCellsAndTakesLuminance) {
  const LightField rgb = RandomField(GridShape{{4, 4, 8, 8}}, 3, 7);
  const GridShape coarse{{2, 4, 4, 2}};
  const LightField y = TruthOnGrid(rgb, coarse, 1, "truth.npy");
  ASSERT_EQ(y.shape(), coarse);
  ASSERT_EQ(y.channels(), 1);
  // One coarse cell by hand: u in {2,3}, v = 1, k in {2,3}, l in {4..7}.
  double sum = 0;
  for (int u = 2; u < 4; ++u)
    for (int k = 2; k < 4; ++k)
      for (int l = 4; l < 8; ++l)
        for (int c = 0; c < 3; ++c) sum += kLuminanceWeights[c] * rgb.at(u, 1, k, l, c);
  EXPECT_NEAR(y.at(1, 1, 1, 1), sum / 16, kFloatSumTolerance * std::fabs(sum));
  // Same channels, same grid: unchanged.
  const LightField same = TruthOnGrid(rgb, rgb.shape(), 3, "truth.npy");
  EXPECT_EQ(RmsDifference(same, rgb), 0.0);
  EXPECT_THROW(TruthOnGrid(rgb, GridShape{{8, 4, 8, 8}}, 1, "truth.npy"), Error);  // coarser truth
  EXPECT_THROW(TruthOnGrid(rgb, coarse, 2, "truth.npy"), Error);
}

// A pipeline cell is the mean of F truth cells with independent noise: its
// variance is the sum of theirs over F^2. Luminance takes (sum w_c sigma_c)^2.
TEST(ErrorBudget, TruthNoiseOnGridSumsVariancesOverFSquared) {
  const LightField var = RandomField(GridShape{{4, 4, 8, 8}}, 3, 11);
  const GridShape coarse{{2, 4, 4, 2}};  // F = 2 * 1 * 2 * 4 = 16
  const LightField y = TruthNoiseOnGrid(var, coarse, 1, "noise.npy");
  ASSERT_EQ(y.shape(), coarse);
  double sum = 0;
  for (int u = 2; u < 4; ++u)
    for (int k = 2; k < 4; ++k)
      for (int l = 4; l < 8; ++l) {
        double sd = 0;
        for (int c = 0; c < 3; ++c) sd += kLuminanceWeights[c] * std::sqrt(var.at(u, 1, k, l, c));
        sum += sd * sd;
      }
  EXPECT_NEAR(y.at(1, 1, 1, 1), sum / (16.0 * 16.0), kFloatSumTolerance * sum / 256);
  // Same grid and channels: unchanged; one level coarser on u alone: pairs summed over 4.
  EXPECT_EQ(RmsDifference(TruthNoiseOnGrid(var, var.shape(), 3, "noise.npy"), var), 0.0);
  const LightField half_u = TruthNoiseOnGrid(var, GridShape{{2, 4, 8, 8}}, 3, "noise.npy");
  EXPECT_FLOAT_EQ(half_u.at(1, 2, 3, 4, 2), (var.at(2, 2, 3, 4, 2) + var.at(3, 2, 3, 4, 2)) / 4.0f);
  EXPECT_THROW(TruthNoiseOnGrid(var, GridShape{{8, 4, 8, 8}}, 1, "noise.npy"), Error);
}

TEST(ErrorBudget, MarginalMapsPartitionTheSquaredError) {
  const GridShape shape{{4, 2, 8, 4}};
  const LightField a = RandomField(shape, 2, 1), b = RandomField(shape, 2, 2);
  const ErrorMaps m = MarginalRmsMaps(a, b);
  ASSERT_EQ(m.uv.size(), 8u);
  ASSERT_EQ(m.kl.size(), 32u);
  const double total = RmsDifference(a, b);
  double uv = 0, kl = 0;
  for (double x : m.uv) uv += x * x;
  for (double x : m.kl) kl += x * x;
  // The mean of the squared marginal RMS over the map is the total mean square.
  EXPECT_NEAR(std::sqrt(uv / 8), total, 1e-9 * total);
  EXPECT_NEAR(std::sqrt(kl / 32), total, 1e-9 * total);
  // One cell by hand.
  double s = 0;
  for (int k = 0; k < 8; ++k)
    for (int l = 0; l < 4; ++l)
      for (int c = 0; c < 2; ++c) s += std::pow(double(a.at(3, 1, k, l, c)) - b.at(3, 1, k, l, c), 2);
  EXPECT_NEAR(m.uv[1 * 4 + 3], std::sqrt(s / 64), 1e-9);
}

}  // namespace
}  // namespace nfp::pipeline
