#include "nfp/codec/codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"

namespace nfp::codec {
namespace {

// Equation 5 is exact in exact arithmetic. What remains is float32 storage:
// the decoded samples are rounded once per transform level (and once by the
// colour rotation), about 1e-7 of the data's scale, which perturbs the
// measured RMS by at most that much.
constexpr double kParsevalRelTolerance = 1e-4;      // |measured - predicted| / predicted
constexpr double kFloatNoiseOfDataRms = 2e-6;       // absolute floor, as a fraction of data RMS

double MeasuredRms(const LightField& original, const CompressedLightField& compressed) {
  return RmsDifference(original, compressed.Decode());
}

void ExpectPredictionExact(const LightField& field, const CompressedLightField& c) {
  const double measured = MeasuredRms(field, c);
  const double predicted = c.stats().predicted_rms;
  EXPECT_NEAR(measured, predicted,
              kParsevalRelTolerance * predicted + kFloatNoiseOfDataRms * c.stats().data_rms)
      << "threshold " << c.stats().threshold_rms << " quantization " << c.stats().quantization_rms;
}

LightField Lamp(int n = 16, int channels = 3) {
  return BaffledLampLightField(GridShape{{n, n, n, n}}, channels);
}

struct Case {
  std::string name;
  ColourMode colour;
  Budget budget;
  Quantization quantization;
};

class PredictionIsExact : public testing::TestWithParam<Case> {};

TEST_P(PredictionIsExact, MeasuredReconstructionErrorEqualsEquationFive) {
  const LightField field = Lamp();
  EncodeOptions options;
  options.colour = GetParam().colour;
  options.budget = GetParam().budget;
  options.quantization = GetParam().quantization;
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  EXPECT_GT(c.stats().predicted_rms, 0.0);
  ExpectPredictionExact(field, c);
}

Quantization Bits(int bits) { return {Quantization::Kind::kBitsPerLevel, bits}; }
Quantization Step(double step) { return {Quantization::Kind::kStep, 12, step}; }
Quantization AutoStep() { return {Quantization::Kind::kAutoStep}; }

INSTANTIATE_TEST_SUITE_P(
    Budgets, PredictionIsExact,
    testing::Values(
        Case{"keep_separate", ColourMode::kSeparate, Budget::KeepCount(5000), {}},
        Case{"keep_joint", ColourMode::kJoint, Budget::KeepCount(5000), {}},
        Case{"keep_opponent", ColourMode::kLumaOpponent, Budget::KeepCount(5000), {}},
        Case{"rms_opponent", ColourMode::kLumaOpponent, Budget::Rms(50.0), {}},
        Case{"relrms_separate", ColourMode::kSeparate, Budget::RelativeRms(0.1), {}},
        Case{"bits8_separate", ColourMode::kSeparate, Budget::Lossless(), Bits(8)},
        Case{"bits12_joint", ColourMode::kJoint, Budget::RelativeRms(0.05), Bits(12)},
        Case{"bits16_opponent", ColourMode::kLumaOpponent, Budget::KeepCount(20000), Bits(16)},
        Case{"step_opponent", ColourMode::kLumaOpponent, Budget::RelativeRms(0.05), Step(20.0)},
        Case{"auto_opponent", ColourMode::kLumaOpponent, Budget::RelativeRms(0.05), AutoStep()},
        Case{"auto_joint", ColourMode::kJoint, Budget::Rms(30.0), AutoStep()},
        Case{"keep_joint_opponent", ColourMode::kJointOpponent, Budget::KeepCount(5000), {}},
        Case{"auto_joint_opponent", ColourMode::kJointOpponent, Budget::RelativeRms(0.05), AutoStep()}),
    [](const testing::TestParamInfo<Case>& p) { return p.param.name; });

TEST(Encode, LosslessReconstructsEveryModeToFloatPrecision) {
  for (ColourMode mode : {ColourMode::kSeparate, ColourMode::kJoint, ColourMode::kLumaOpponent,
                          ColourMode::kJointOpponent}) {
    const LightField field = Lamp(8);
    EncodeOptions options;
    options.colour = mode;
    const CompressedLightField c = CompressedLightField::Encode(field, options);
    EXPECT_EQ(c.stats().predicted_rms, 0.0);
    EXPECT_LE(MeasuredRms(field, c), kFloatNoiseOfDataRms * field.Rms()) << ColourModeName(mode);
  }
}

TEST(Encode, RmsTargetIsMetWithTheFewestCoefficients) {
  const LightField field = Lamp();
  EncodeOptions options;
  options.colour = ColourMode::kSeparate;
  options.budget = Budget::Rms(40.0);
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  EXPECT_LE(c.stats().predicted_rms, 40.0);
  options.budget = Budget::KeepCount(c.stats().kept_coefficients - 1);
  const CompressedLightField fewer = CompressedLightField::Encode(field, options);
  EXPECT_GT(fewer.stats().predicted_rms, 40.0);
}

TEST(Encode, KeepCountKeepsExactlyThatManyAndTheLargest) {
  const LightField field = Lamp(8, 1);
  EncodeOptions options;
  options.budget = Budget::KeepCount(100);
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  EXPECT_EQ(c.stats().kept_coefficients, 100);
  // Every kept value is at least as large as every dropped one.
  std::vector<float> all = field.data();
  ForwardHaar(field.shape(), all);
  std::vector<float> kept(all.size());
  c.trees()[0].Scatter(kept);
  float smallest_kept = std::numeric_limits<float>::max(), largest_dropped = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    if (kept[i] != 0.0f) smallest_kept = std::min(smallest_kept, std::abs(kept[i]));
    else largest_dropped = std::max(largest_dropped, std::abs(all[i]));
  }
  EXPECT_GE(smallest_kept, largest_dropped);
}

TEST(Encode, RelativeRmsIsAgainstTheDataRms) {
  const LightField field = Lamp();
  EncodeOptions options;
  options.budget = Budget::RelativeRms(0.15);
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  EXPECT_NEAR(c.stats().data_rms, field.Rms(), 1e-9 * field.Rms());
  EXPECT_LE(c.stats().predicted_relative_rms, 0.15);
  EXPECT_GT(c.stats().predicted_relative_rms, 0.12);  // not far under: the count is minimal
  EXPECT_LE(MeasuredRms(field, c) / field.Rms(), 0.15 + kParsevalRelTolerance);
}

TEST(Encode, MoreBitsMeanLessQuantizationError) {
  const LightField field = Lamp(8);
  double previous = std::numeric_limits<double>::max();
  for (int bits : {8, 10, 12, 14, 16}) {
    EncodeOptions options;
    options.quantization = Bits(bits);
    const CompressedLightField c = CompressedLightField::Encode(field, options);
    EXPECT_LT(c.stats().quantization_rms, previous) << bits;
    previous = c.stats().quantization_rms;
    ExpectPredictionExact(field, c);
  }
}

TEST(Encode, AutoStepSpendsItsShareAndMeetsTheTarget) {
  const LightField field = Lamp();
  EncodeOptions options;
  options.budget = Budget::RelativeRms(0.05);
  options.quantization = AutoStep();
  const CompressedLightField c = CompressedLightField::Encode(field, options);
  EXPECT_LE(c.stats().predicted_relative_rms, 0.05 * (1 + 1e-12));
  EXPECT_GT(c.stats().quantization_rms, 0.0);
  const double target = 0.05 * field.Rms();
  EXPECT_LE(c.stats().quantization_rms, target);
}

TEST(Encode, AllZerosIsAnEmptyRoot) {
  const LightField field(GridShape{{8, 8, 8, 8}}, 3);
  const CompressedLightField c = CompressedLightField::Encode(field, {});
  EXPECT_EQ(c.stats().kept_coefficients, 0);
  EXPECT_EQ(c.stats().predicted_rms, 0.0);
  EXPECT_EQ(c.stats().predicted_relative_rms, 0.0);
  EXPECT_EQ(MeasuredRms(field, c), 0.0);
  EncodeOptions options;
  options.budget = Budget::RelativeRms(0.1);
  EXPECT_EQ(CompressedLightField::Encode(field, options).stats().kept_coefficients, 0);
}

TEST(Encode, OneHotSampleIsExactWithItsAncestors) {
  LightField field(GridShape{{16, 16, 16, 16}}, 1);
  field.at(5, 9, 2, 14) = 1000.0f;
  const CompressedLightField c = CompressedLightField::Encode(field, {});
  EXPECT_EQ(c.stats().kept_coefficients, 1 + 15 * 4);
  EXPECT_EQ(c.stats().nodes, 4);
  EXPECT_LE(MeasuredRms(field, c), 1e-4);
}

class Magnitudes : public testing::TestWithParam<float> {};

TEST_P(Magnitudes, TinyAndHugeValuesRoundTripRelatively) {
  const float scale = GetParam();
  LightField field = RandomLightField(GridShape{{16, 16, 8, 8}}, 1, 5, 0.5f, 1.0f);
  for (float& x : field.data()) x *= scale;
  const CompressedLightField c = CompressedLightField::Encode(field, {});
  EXPECT_LE(MeasuredRms(field, c), kFloatNoiseOfDataRms * field.Rms());
  EncodeOptions options;
  options.budget = Budget::RelativeRms(0.01);
  options.quantization = Bits(12);
  const CompressedLightField q = CompressedLightField::Encode(field, options);
  ExpectPredictionExact(field, q);
  EXPECT_LE(q.stats().predicted_relative_rms, 0.01 + 1e-12 + q.stats().quantization_rms / field.Rms());
}

INSTANTIATE_TEST_SUITE_P(Extremes, Magnitudes, testing::Values(1e-30f, 1.0f, 1e30f),
                         [](const testing::TestParamInfo<float>& p) {
                           return p.index == 0 ? std::string("tiny") : p.index == 1 ? "unit" : "huge";
                         });

TEST(Encode, NonFiniteInputIsAClearError) {
  LightField field(GridShape{{4, 4, 4, 4}}, 1);
  field.at(1, 2, 3, 0) = std::numeric_limits<float>::infinity();
  try {
    CompressedLightField::Encode(field, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().value, "Inf");
    EXPECT_NE(e.info().field.find("u=1, v=2, kappa=3"), std::string::npos);
  }
  field.at(1, 2, 3, 0) = std::nanf("");
  EXPECT_THROW(CompressedLightField::Encode(field, {}), Error);
}

TEST(Encode, CoefficientOverflowIsAClearError) {
  LightField field(GridShape{{16, 16, 16, 16}}, 1);
  for (float& x : field.data()) x = 3e38f;  // the root would be 3e38 * 256
  EXPECT_THROW(CompressedLightField::Encode(field, {}), Error);
}

TEST(EncodeOptions, ValidationNamesTheField) {
  auto field_of = [](const EncodeOptions& o) {
    try {
      o.Validate();
    } catch (const Error& e) {
      return e.info().field;
    }
    return std::string("valid");
  };
  EncodeOptions o;
  EXPECT_EQ(field_of(o), "valid");
  o.budget = Budget::Rms(-1);
  EXPECT_EQ(field_of(o), "budget.rms");
  o.budget = Budget::KeepCount(0);
  EXPECT_EQ(field_of(o), "budget.keep");
  o = {};
  o.quantization = Bits(20);
  EXPECT_EQ(field_of(o), "quantization.bits");
  o.quantization = AutoStep();
  EXPECT_EQ(field_of(o), "quantization");  // needs an error budget
  o = {};
  o.channel_weights[1] = std::nan("");
  EXPECT_EQ(field_of(o), "channel_weights[1]");
  o = {};
  o.patch.width_m = 0;
  EXPECT_EQ(field_of(o), "patch.size");
}

TEST(ColourBasis, LumaOpponentIsOrthonormalWithLuminanceFirst) {
  const auto b = LumaOpponentBasis();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int c = 0; c < 3; ++c) dot += b[i][c] * b[j][c];
      EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, 1e-15);
    }
  const double norm = std::hypot(kLuminanceWeights[0], kLuminanceWeights[1], kLuminanceWeights[2]);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[0][c] * norm, kLuminanceWeights[c], 1e-15);
}

}  // namespace
}  // namespace nfp::codec
