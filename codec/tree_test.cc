#include "nfp/codec/internal/tree.h"

#include <gtest/gtest.h>

#include <random>

#include "nfp/core/synthetic.h"

namespace nfp::codec {
namespace {

// Point evaluation sums at most 16 terms per level in double and rounds once;
// against the float inverse transform they agree to float precision.
constexpr double kEvalAbsTolerance = 1e-5;  // worst case, data in [0, 1)

struct Dense {
  LightField field;
  std::vector<float> coefficients;
};

Dense Transform(const LightField& field) {
  Dense d{field, field.data()};
  for (int c = 0; c < field.channels(); ++c) {
    ForwardHaar(field.shape(), std::span<float>(d.coefficients).subspan(c * field.samples(), field.samples()));
  }
  return d;
}

class TreeShapes : public testing::TestWithParam<GridShape> {};

TEST_P(TreeShapes, EvalSampleEqualsDenseAndScatterInverts) {
  const GridShape shape = GetParam();
  const Dense d = Transform(RandomLightField(shape, 3, 7));
  const CoefficientTree tree = CoefficientTree::Build(shape, 3, d.coefficients);
  std::vector<float> back(d.coefficients.size());
  tree.Scatter(back);
  EXPECT_EQ(back, d.coefficients);
  float out[3];
  for (int l = 0; l < shape.nl(); ++l)
    for (int k = 0; k < shape.nk(); ++k)
      for (int v = 0; v < shape.nv(); ++v)
        for (int u = 0; u < shape.nu(); ++u) {
          tree.EvalSample({u, v, k, l}, out);
          for (int c = 0; c < 3; ++c) ASSERT_NEAR(out[c], d.field.at(u, v, k, l, c), kEvalAbsTolerance);
        }
}

INSTANTIATE_TEST_SUITE_P(Shapes, TreeShapes,
                         testing::Values(GridShape{{1, 1, 1, 1}}, GridShape{{2, 2, 2, 2}},
                                         GridShape{{8, 4, 2, 1}}, GridShape{{1, 2, 4, 8}},
                                         GridShape{{16, 8, 8, 4}}),
                         [](const auto& p) { return "s" + p.param.ToString(); });

TEST(Tree, SparseInputGivesSparseTree) {
  const GridShape shape{{16, 16, 16, 16}};
  std::vector<float> data(shape.samples(), 0.0f);
  data[shape.Index(3, 5, 6, 1)] = 2.0f;
  ForwardHaar(shape, data);
  const CoefficientTree tree = CoefficientTree::Build(shape, 1, data);
  EXPECT_EQ(tree.nodes(), 4u);  // one path: a node per level
  EXPECT_EQ(tree.slots(), 1u + 15u * 4u);
  float out = 0;
  tree.EvalSample({3, 5, 6, 1}, &out);
  EXPECT_NEAR(out, 2.0f, kEvalAbsTolerance);
  tree.EvalSample({3, 5, 6, 2}, &out);
  EXPECT_NEAR(out, 0.0f, kEvalAbsTolerance);
}

TEST(Tree, AllZeroIsOneEmptyRoot) {
  const GridShape shape{{4, 4, 4, 4}};
  std::vector<float> data(shape.samples(), 0.0f);
  const CoefficientTree tree = CoefficientTree::Build(shape, 1, data);
  EXPECT_EQ(tree.nodes(), 1u);
  EXPECT_EQ(tree.slots(), 0u);
  float out = 1;
  tree.EvalSample({1, 2, 3, 0}, &out);
  EXPECT_EQ(out, 0.0f);
}

TEST(Tree, QuadrilinearHitsCellCentresAndInterpolatesBetween) {
  const GridShape shape{{4, 4, 4, 4}};
  const Dense d = Transform(RandomLightField(shape, 1, 3));
  const CoefficientTree tree = CoefficientTree::Build(shape, 1, d.coefficients);
  float out = 0;
  tree.Eval({1.5 / 4, 2.5 / 4, 0.5 / 4, 3.5 / 4}, Interpolation::kQuadrilinear, &out);
  EXPECT_NEAR(out, d.field.at(1, 2, 0, 3), kEvalAbsTolerance);
  // Halfway between u = 1 and u = 2 centres.
  tree.Eval({2.0 / 4, 2.5 / 4, 0.5 / 4, 3.5 / 4}, Interpolation::kQuadrilinear, &out);
  EXPECT_NEAR(out, 0.5 * (d.field.at(1, 2, 0, 3) + d.field.at(2, 2, 0, 3)), kEvalAbsTolerance);
  // Outside the domain: zero; NaN propagates.
  tree.Eval({1.5, 0.5, 0.5, 0.5}, Interpolation::kNearest, &out);
  EXPECT_EQ(out, 0.0f);
  tree.Eval({std::nan(""), 0.5, 0.5, 0.5}, Interpolation::kNearest, &out);
  EXPECT_TRUE(std::isnan(out));
}

}  // namespace
}  // namespace nfp::codec
