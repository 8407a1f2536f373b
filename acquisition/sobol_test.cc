#include "nfp/acquisition/sobol.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace nfp::acquisition {
namespace {

// The first eight points of Joe & Kuo's 4D sequence (new-joe-kuo-6.21201),
// as their generator and scipy.stats.qmc.Sobol(4, scramble=False) print them.
TEST(Sobol, MatchesJoeKuoFirstPoints) {
  const double expected[8][4] = {{0, 0, 0, 0},           {0.5, 0.5, 0.5, 0.5},       {0.75, 0.25, 0.25, 0.25},
                                 {0.25, 0.75, 0.75, 0.75}, {0.375, 0.375, 0.625, 0.875}, {0.875, 0.875, 0.125, 0.375},
                                 {0.625, 0.125, 0.875, 0.625}, {0.125, 0.625, 0.375, 0.125}};
  for (uint32_t i = 0; i < 8; ++i) {
    const std::array<uint32_t, kSobolDimensions> x = SobolPoint32(i);
    for (int d = 0; d < 4; ++d) EXPECT_EQ(x[d] * 0x1p-32, expected[i][d]) << "point " << i << " dim " << d;
  }
}

// Every prefix of 2^m points puts exactly one point in each interval
// [j/2^m, (j+1)/2^m) of each dimension; Owen scrambling keeps that (it
// permutes the intervals at every level). Dimensions 1 and 2 form a
// (0, 2)-sequence: one point in each of the 2^m elementary boxes of any
// shape 2^-a x 2^-(m-a).
TEST(Sobol, ScrambledPrefixesStayStratified) {
  for (uint64_t seed : {uint64_t{0}, uint64_t{1}, uint64_t{12345}}) {
    for (int m = 1; m <= 10; ++m) {
      const uint32_t n = 1u << m;
      std::vector<std::array<double, kSobolDimensions>> points;
      for (uint32_t i = 0; i < n; ++i) points.push_back(ScrambledSobol(i, seed));
      for (int d = 0; d < kSobolDimensions; ++d) {
        std::set<uint32_t> cells;
        for (const auto& p : points) cells.insert(static_cast<uint32_t>(p[d] * n));
        EXPECT_EQ(cells.size(), n) << "seed " << seed << " m " << m << " dim " << d;
      }
      for (int a = 0; a <= m; ++a) {
        std::set<uint64_t> boxes;
        for (const auto& p : points) {
          boxes.insert((uint64_t(p[0] * (1u << a)) << 32) | uint64_t(p[1] * (1u << (m - a))));
        }
        EXPECT_EQ(boxes.size(), n) << "seed " << seed << " m " << m << " split " << a;
      }
    }
  }
}

// Scrambles are seeds apart: another seed moves every coordinate of a point
// (not a check of randomness, only that the seed reaches every dimension).
TEST(Sobol, SeedsGiveDifferentScrambles) {
  for (uint32_t i = 0; i < 16; ++i) {
    const auto a = ScrambledSobol(i, 1), b = ScrambledSobol(i, 2);
    for (int d = 0; d < kSobolDimensions; ++d) EXPECT_NE(a[d], b[d]) << "point " << i << " dim " << d;
  }
}

// Unbiased: the mean of x_d over many independent scrambles of one point is
// 1/2; 4096 scrambles give a standard error of 0.29 / 64 = 0.0045, so 0.02
// is over four of them.
TEST(Sobol, ScrambledPointIsUniform) {
  for (uint32_t i : {0u, 5u, 1000u}) {
    std::array<double, kSobolDimensions> mean{};
    const int n = 4096;
    for (int s = 0; s < n; ++s) {
      const auto p = ScrambledSobol(i, static_cast<uint64_t>(s));
      for (int d = 0; d < kSobolDimensions; ++d) mean[d] += p[d] / n;
    }
    for (int d = 0; d < kSobolDimensions; ++d) EXPECT_NEAR(mean[d], 0.5, 0.02) << "point " << i << " dim " << d;
  }
}

}  // namespace
}  // namespace nfp::acquisition
