#include "nfp/codec/slice.h"

#include <gtest/gtest.h>

#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"

namespace nfp::codec {
namespace {

// Slices sum the same coefficients as the dense inverse transform, in a
// different order and in double: they agree to float rounding of the data.
constexpr double kSliceRelTolerance = 2e-6;  // worst case, relative to the data's max

struct Fixture {
  LightField field;
  CompressedLightField compressed;
  LightField decoded;
};

Fixture Make(const GridShape& shape, Budget budget, ColourMode colour = ColourMode::kSeparate) {
  Fixture f{BaffledLampLightField(shape, 3), {}, {}};
  EncodeOptions options;
  options.budget = budget;
  options.colour = colour;
  f.compressed = CompressedLightField::Encode(f.field, options);
  f.decoded = f.compressed.Decode();
  return f;
}

double MaxAbs(const LightField& f) {
  double m = 0;
  for (float x : f.data()) m = std::max(m, double(std::abs(x)));
  return m;
}

// Box average of the decoded field over a block of cells.
double BlockMean(const LightField& f, int c, std::array<int, 4> lo, std::array<int, 4> hi) {
  double sum = 0;
  int n = 0;
  for (int l = lo[3]; l < hi[3]; ++l)
    for (int k = lo[2]; k < hi[2]; ++k)
      for (int v = lo[1]; v < hi[1]; ++v)
        for (int u = lo[0]; u < hi[0]; ++u, ++n) sum += f.at(u, v, k, l, c);
  return sum / n;
}

struct SliceCase {
  std::string name;
  GridShape shape;
  Budget budget;
  ColourMode colour;
};

class Slices : public testing::TestWithParam<SliceCase> {};

TEST_P(Slices, FullResolutionEqualsTheDenseReconstruction) {
  const auto& p = GetParam();
  const Fixture f = Make(p.shape, p.budget, p.colour);
  const double tol = kSliceRelTolerance * MaxAbs(f.field);
  const GridShape& s = p.shape;
  for (int k : {0, s.nk() / 2, s.nk() - 1})
    for (int l : {0, s.nl() / 3, s.nl() - 1}) {
      const Image img = DirectionalSlice(f.compressed, (k + 0.5) / s.nk(), (l + 0.5) / s.nl());
      ASSERT_EQ(img.width, s.nu());
      ASSERT_EQ(img.height, s.nv());
      for (int v = 0; v < s.nv(); ++v)
        for (int u = 0; u < s.nu(); ++u)
          for (int c = 0; c < 3; ++c) ASSERT_NEAR(img.at(u, v, c), f.decoded.at(u, v, k, l, c), tol);
    }
  for (int u : {0, s.nu() - 1})
    for (int v : {0, s.nv() / 2}) {
      const Image img = PositionalSlice(f.compressed, (u + 0.5) / s.nu(), (v + 0.5) / s.nv());
      ASSERT_EQ(img.width, s.nk());
      ASSERT_EQ(img.height, s.nl());
      for (int l = 0; l < s.nl(); ++l)
        for (int k = 0; k < s.nk(); ++k)
          for (int c = 0; c < 3; ++c) ASSERT_NEAR(img.at(k, l, c), f.decoded.at(u, v, k, l, c), tol);
    }
}

TEST_P(Slices, EveryLevelOfDetailIsTheMipmapOfTheFullSlice) {
  const auto& p = GetParam();
  const Fixture f = Make(p.shape, p.budget, p.colour);
  const double tol = kSliceRelTolerance * MaxAbs(f.field);
  const GridShape& s = p.shape;
  const int k = s.nk() / 2, l = s.nl() / 2 - (s.nl() > 1 ? 1 : 0);
  const Image full = DirectionalSlice(f.compressed, (k + 0.5) / s.nk(), (l + 0.5) / s.nl());
  const int levels = f.compressed.trees()[0].levels().levels();
  for (int level = 0; level <= levels; ++level) {
    if (s.samples() == 1 && level > 0) break;
    const Image img = DirectionalSlice(f.compressed, (k + 0.5) / s.nk(), (l + 0.5) / s.nl(), {level});
    const int bx = s.nu() / img.width, by = s.nv() / img.height;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c) {
          double mean = 0;
          for (int v = y * by; v < (y + 1) * by; ++v)
            for (int u = x * bx; u < (x + 1) * bx; ++u) mean += full.at(u, v, c);
          mean /= bx * by;
          ASSERT_NEAR(img.at(x, y, c), mean, tol) << "level " << level;
        }
  }
}

TEST_P(Slices, TruncatedLevelsAreTheSliceOfTheFourDimensionalBoxFilter) {
  const auto& p = GetParam();
  const Fixture f = Make(p.shape, p.budget, p.colour);
  const double tol = kSliceRelTolerance * MaxAbs(f.field);
  const GridShape& s = p.shape;
  const auto log2 = s.log2();
  const int j = *std::max_element(log2.begin(), log2.end());
  const int k = s.nk() - 1, l = 0;
  for (int level = 0; level <= j; ++level) {
    const Image img = DirectionalSlice(f.compressed, (k + 0.5) / s.nk(), (l + 0.5) / s.nl(),
                                       {level, SliceFilter::kTruncate});
    // Cell size at `level` along each axis: 2^min(log2 N, J - level).
    std::array<int, 4> cell{};
    for (int a = 0; a < 4; ++a) cell[a] = 1 << std::min(log2[a], j - level);
    const int k0 = k / cell[2] * cell[2], l0 = l / cell[3] * cell[3];
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c) {
          const double mean = BlockMean(f.decoded, c, {x * cell[0], y * cell[1], k0, l0},
                                        {(x + 1) * cell[0], (y + 1) * cell[1], k0 + cell[2], l0 + cell[3]});
          ASSERT_NEAR(img.at(x, y, c), mean, tol) << "level " << level;
        }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, Slices,
    testing::Values(SliceCase{"lossless_16", GridShape{{16, 16, 16, 16}}, Budget::Lossless(), ColourMode::kSeparate},
                    SliceCase{"sparse_16_opponent", GridShape{{16, 16, 16, 16}}, Budget::RelativeRms(0.2),
                              ColourMode::kLumaOpponent},
                    SliceCase{"joint_unequal", GridShape{{32, 8, 4, 16}}, Budget::KeepCount(3000), ColourMode::kJoint},
                    SliceCase{"thin", GridShape{{2, 16, 8, 1}}, Budget::Lossless(), ColourMode::kSeparate},
                    SliceCase{"single", GridShape{{1, 1, 1, 1}}, Budget::Lossless(), ColourMode::kSeparate}),
    [](const testing::TestParamInfo<SliceCase>& p) { return p.param.name; });

TEST(Slice, OutOfRangeArgumentsAreClearErrors) {
  const Fixture f = Make(GridShape{{4, 4, 4, 4}}, Budget::Lossless());
  EXPECT_THROW(DirectionalSlice(f.compressed, 1.5, 0.5), Error);
  EXPECT_THROW(DirectionalSlice(f.compressed, std::nan(""), 0.5), Error);
  EXPECT_THROW(PositionalSlice(f.compressed, 0.5, -0.1), Error);
  EXPECT_THROW(DirectionalSlice(f.compressed, 0.5, 0.5, {3}), Error);
  EXPECT_NO_THROW(DirectionalSlice(f.compressed, 1.0, 0.0, {2}));
}

}  // namespace
}  // namespace nfp::codec
