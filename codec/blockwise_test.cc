#include "nfp/codec/blockwise.h"

#include <gtest/gtest.h>

#include <string>

#include "encode_internal.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"

namespace nfp::codec {
namespace {

Quantization AutoStep() { return {Quantization::Kind::kAutoStep}; }
Quantization Bits(int bits) { return {Quantization::Kind::kBitsPerLevel, bits}; }
Quantization Step(double step) { return {Quantization::Kind::kStep, 12, step}; }

// Values from a set of three, so that many coefficients tie in magnitude and
// the ranking's tie-break by position decides across blocks.
LightField Ties(const GridShape& shape) {
  LightField f(shape, 1);
  for (int l = 0; l < shape.nl(); ++l)
    for (int k = 0; k < shape.nk(); ++k)
      for (int v = 0; v < shape.nv(); ++v)
        for (int u = 0; u < shape.nu(); ++u) f.at(u, v, k, l) = static_cast<float>((u + 2 * v + k + l) % 3);
  return f;
}

void ExpectSameFile(const LightField& field, int side_log2, const EncodeOptions& options, const std::string& what) {
  SCOPED_TRACE(what + ", grid " + field.shape().ToString() + ", block side 2^" + std::to_string(side_log2));
  const CompressedLightField whole = CompressedLightField::Encode(field, options);
  const CompressedLightField blocks = EncodeInBlocks(field, side_log2, options);
  EXPECT_EQ(SerializeWlf(whole, 3), SerializeWlf(blocks, 3));
  EXPECT_EQ(whole.stats().kept_coefficients, blocks.stats().kept_coefficients);
  EXPECT_EQ(whole.stats().predicted_rms, blocks.stats().predicted_rms);
}

struct Budgeted {
  std::string name;
  Budget budget;
  Quantization quantization;
};

const std::vector<Budgeted>& Budgets() {
  static const std::vector<Budgeted> budgets = {
      {"lossless", Budget::Lossless(), {}},
      {"rel-rms 5 % auto step (the presets')", Budget::RelativeRms(0.05), AutoStep()},
      {"rms, float", Budget::Rms(0.02), {}},
      {"keep 300", Budget::KeepCount(300), Bits(10)},
      {"rel-rms 2 %, step", Budget::RelativeRms(0.02), Step(1e-3)},
  };
  return budgets;
}

TEST(Blockwise, AssembledFileIsTheWholeGridEncodeForEveryBudgetAndBlockSide) {
  // The presets' shape (finer directions than cells) and a cube; the lamp is smooth, Ties is not.
  for (const GridShape& shape : {GridShape{{8, 8, 16, 16}}, GridShape{{16, 16, 16, 16}}}) {
    const LightField lamp = BaffledLampLightField(shape, 1);
    for (int side = 0; side <= 4; ++side) {
      for (const Budgeted& b : Budgets()) {
        EncodeOptions options;
        options.budget = b.budget;
        options.quantization = b.quantization;
        ExpectSameFile(lamp, side, options, b.name);
      }
    }
  }
}

TEST(Blockwise, SelectionCrossesBlocksAndTiesAreBrokenAsInTheWholeGrid) {
  const GridShape shape{{16, 8, 8, 4}};
  const LightField field = Ties(shape);
  EncodeOptions options;
  options.budget = Budget::RelativeRms(0.3);
  const CompressedLightField whole = CompressedLightField::Encode(field, options);
  // The budget drops some coefficients and keeps others: a real selection.
  ASSERT_LT(whole.stats().kept_coefficients, whole.stats().nonzero_coefficients);
  ASSERT_GT(whole.stats().kept_coefficients, 1);
  for (int side = 0; side <= 3; ++side) ExpectSameFile(field, side, options, "ties");
}

TEST(Blockwise, ColourModesAndWeightsMatchTheWholeGrid) {
  const LightField rgb = BaffledLampLightField(GridShape{{8, 8, 8, 8}}, 3);
  for (ColourMode colour : {ColourMode::kSeparate, ColourMode::kJoint, ColourMode::kLumaOpponent,
                            ColourMode::kJointOpponent}) {
    EncodeOptions options;
    options.colour = colour;
    options.budget = Budget::RelativeRms(0.05);
    options.quantization = AutoStep();
    options.channel_weights = {1.0, 0.5, 0.25, 1.0};
    ExpectSameFile(rgb, 2, options, ColourModeName(colour));
  }
}

TEST(Blockwise, ByteBudgetSearchesTheSameFiles) {
  const LightField lamp = BaffledLampLightField(GridShape{{8, 8, 8, 8}}, 1);
  EncodeOptions options;
  options.budget = Budget::Bytes(1500);
  ExpectSameFile(lamp, 2, options, "1500 bytes");
}

TEST(Blockwise, SpatialTreeSumOfBlockSumsIsTheWholeSum) {
  // One and many halves of its last bit: added to 1 one by one each rounds
  // away (ties to even), added to each other first they count, so the order
  // of the additions shows in the sum.
  const int nu = 16, nv = 4;
  std::vector<double> cells(nu * nv, 0x1p-53);
  cells[0] = 1.0;
  const double whole = encoding::SpatialTreeSum(cells, nu, nv);
  for (int side_log2 = 0; side_log2 <= 4; ++side_log2) {
    const int bu = std::min(nu, 1 << side_log2), bv = std::min(nv, 1 << side_log2);
    std::vector<double> block_sums;
    for (int by = 0; by < nv / bv; ++by)
      for (int bx = 0; bx < nu / bu; ++bx) {
        std::vector<double> block;
        for (int v = 0; v < bv; ++v)
          for (int u = 0; u < bu; ++u) block.push_back(cells[(by * bv + v) * nu + bx * bu + u]);
        block_sums.push_back(encoding::SpatialTreeSum(block, bu, bv));
      }
    EXPECT_EQ(encoding::SpatialTreeSum(block_sums, nu / bu, nv / bv), whole) << "side 2^" << side_log2;
  }
  double sequential = 0.0;
  for (double x : cells) sequential += x;
  // The check above could not fail if every order gave this sum.
  EXPECT_NE(sequential, whole);
}

TEST(Blockwise, RefusesBadSidesAndMissingOrRepeatedBlocks) {
  const GridShape shape{{8, 8, 4, 4}};
  EXPECT_THROW(SpatialBlocks(shape, 4), Error);
  EXPECT_THROW(SpatialBlocks(shape, -1), Error);
  const LightField field = BaffledLampLightField(shape, 1);
  const SpatialBlocks blocks(shape, 2);
  ASSERT_EQ(blocks.count(), 4);
  EncodeOptions options;
  auto parts = [&](std::vector<int64_t> ids) {
    std::vector<BlockCoefficients> out;
    for (int64_t b : ids) out.push_back(TransformBlock(blocks, b, ExtractBlock(field, blocks, b), options));
    return out;
  };
  EXPECT_THROW(AssembleBlocks(blocks, parts({0, 1, 2}), options), Error);
  EXPECT_THROW(AssembleBlocks(blocks, parts({0, 1, 2, 2}), options), Error);
  EXPECT_THROW(TransformBlock(blocks, 4, ExtractBlock(field, blocks, 0), options), Error);
  EXPECT_THROW(TransformBlock(blocks, 0, field, options), Error);
  // In any order, each once: the whole grid's file.
  EXPECT_EQ(SerializeWlf(AssembleBlocks(blocks, parts({3, 1, 0, 2}), options), 3),
            SerializeWlf(CompressedLightField::Encode(field, options), 3));
}

}  // namespace
}  // namespace nfp::codec
