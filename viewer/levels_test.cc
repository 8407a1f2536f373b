// Levels of detail against their definition: the field box-averaged over the
// supports of the level-n nodes, computed from the dense samples directly.
#include "nfp/viewer/levels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "nfp/codec/internal/haar.h"
#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"

namespace nfp::viewer {
namespace {

// Lossless float32 coefficients of a double transform, summed over at most
// 16 levels of a walk: a few ulps of the field's scale (values in [0, 1)).
constexpr double kLosslessAbs = 1e-5;

// The mean of `field` channel c over the block of 2^shift[a] samples per axis containing `index`.
double BlockMean(const LightField& field, int c, const std::array<int, 4>& index, const std::array<int, 4>& shift) {
  std::array<int, 4> lo, hi;
  for (int a = 0; a < 4; ++a) {
    lo[a] = (index[a] >> shift[a]) << shift[a];
    hi[a] = lo[a] + (1 << shift[a]);
  }
  double sum = 0.0;
  int64_t count = 0;
  const GridShape& s = field.shape();
  for (int l = lo[3]; l < hi[3]; ++l)
    for (int k = lo[2]; k < hi[2]; ++k)
      for (int v = lo[1]; v < hi[1]; ++v)
        for (int u = lo[0]; u < hi[0]; ++u, ++count) sum += field.channel(c)[s.Index(u, v, k, l)];
  return sum / static_cast<double>(count);
}

struct LevelCase {
  const char* name;
  codec::ColourMode colour;
  int channels;
};

class Levels : public testing::TestWithParam<LevelCase> {};

TEST_P(Levels, EachLevelIsTheBoxAverageOverItsNodes) {
  // Unequal axes, so that some axes stop splitting before others.
  const GridShape shape = MakeGridShape(8, 2, 16, 4);
  const LightField field = RandomLightField(shape, GetParam().channels, 17);
  codec::EncodeOptions options;
  options.colour = GetParam().colour;
  const codec::CompressedLightField compressed = codec::CompressedLightField::Encode(field, options);
  const codec::HaarLevels haar(shape);
  const int levels = haar.levels();
  ASSERT_EQ(levels, 4);
  for (int level = 0; level <= levels; ++level) {
    const codec::CompressedLightField cut = TruncateToLevel(compressed, level);
    // The block a level-n node covers: the whole grid at 0, one sample at the full level.
    std::array<int, 4> shift = {0, 0, 0, 0};
    if (level < levels)
      for (int a = 0; a < 4; ++a) shift[a] = haar.shift(level, a);
    if (level == 0) shift = shape.log2();
    double worst = 0.0;
    std::vector<float> value(field.channels());
    for (int l = 0; l < shape.nl(); ++l)
      for (int k = 0; k < shape.nk(); ++k)
        for (int v = 0; v < shape.nv(); ++v)
          for (int u = 0; u < shape.nu(); ++u) {
            // Cell centres, nearest: the cell's own value.
            const std::array<double, 4> q = {(u + 0.5) / shape.nu(), (v + 0.5) / shape.nv(), (k + 0.5) / shape.nk(),
                                             (l + 0.5) / shape.nl()};
            cut.Eval(q, codec::Interpolation::kNearest, value.data());
            for (int c = 0; c < field.channels(); ++c)
              worst = std::max(worst, std::abs(value[c] - BlockMean(field, c, {u, v, k, l}, shift)));
          }
    EXPECT_LT(worst, kLosslessAbs) << "level " << level;
  }
}

INSTANTIATE_TEST_SUITE_P(Colour, Levels,
                         testing::Values(LevelCase{"grey", codec::ColourMode::kSeparate, 1},
                                         LevelCase{"rgb_joint", codec::ColourMode::kJoint, 3},
                                         LevelCase{"rgb_opponent", codec::ColourMode::kLumaOpponent, 3}),
                         [](const testing::TestParamInfo<LevelCase>& param_info) { return std::string(param_info.param.name); });

TEST(Levels, TheFullLevelIsTheTreeAndCoarserOnesAreSmaller) {
  const LightField field = RandomLightField(MakeGridShape(8, 8, 8, 8), 1, 3);
  const codec::CompressedLightField compressed = codec::CompressedLightField::Encode(field, {});
  const codec::CoefficientTree& tree = compressed.trees().front();
  const int levels = tree.levels().levels();
  const codec::CoefficientTree full = TruncateTreeToLevel(tree, levels);
  EXPECT_TRUE(std::ranges::equal(full.node_records(), tree.node_records()));
  EXPECT_TRUE(std::ranges::equal(full.values(), tree.values()));
  size_t previous = 0;
  for (int level = 0; level <= levels; ++level) {
    const size_t nodes = TruncateTreeToLevel(tree, level).nodes();
    EXPECT_GT(nodes, level <= 1 ? 0 : previous) << "level " << level;
    previous = nodes;
  }
  EXPECT_EQ(TruncateTreeToLevel(tree, 0).values().size(), 1u) << "the mean alone";
  EXPECT_THROW(TruncateTreeToLevel(tree, levels + 1), Error);
  EXPECT_THROW(TruncateTreeToLevel(tree, -1), Error);
}

}  // namespace
}  // namespace nfp::viewer
