// Encoding a dense light field into a compressed one, and using it.
//
// CompressedLightField is the codec's product: one or more coefficient trees
// (per channel, joint, or in an orthonormal luminance-opponent colour basis),
// with the patch geometry, the quantization used, and an exact account of the
// error. The error is exact because the transform is orthonormal: by Parseval
// (the paper's equation 5) the RMS error of dropping or rounding coefficients
// is sqrt(sum of the squared changes / number of samples), and the colour
// bases used are orthonormal too.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "nfp/codec/internal/tree.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::codec {

namespace encoding {
struct RankedCoefficients;  // codec/encode_internal.h
}

// How colour channels map to trees.
enum class ColourMode : uint8_t {
  kSeparate = 0,      // one tree per channel
  kJoint = 1,         // one tree, every slot holds all channels
  kLumaOpponent = 2,  // RGB only: orthonormal basis (luminance, two opponents), one tree each
  kJointOpponent = 3,  // RGB only: that basis, in one joint tree
};
inline bool IsJoint(ColourMode m) { return m == ColourMode::kJoint || m == ColourMode::kJointOpponent; }
inline bool IsOpponent(ColourMode m) {
  return m == ColourMode::kLumaOpponent || m == ColourMode::kJointOpponent;
}
const char* ColourModeName(ColourMode mode);
ColourMode ParseColourMode(const std::string& name);  // "separate", "joint", "opponent", "joint-opponent"

// What to keep. Thresholding always keeps the largest (weighted) magnitudes.
struct Budget {
  enum class Kind : uint8_t { kLossless, kKeepCount, kRms, kRelativeRms, kBytes };
  Kind kind = Kind::kLossless;
  double value = 0.0;  // count, RMS (units of L), relative RMS (fraction), or bytes

  static Budget Lossless() { return {Kind::kLossless, 0.0}; }
  static Budget KeepCount(int64_t n) { return {Kind::kKeepCount, static_cast<double>(n)}; }
  static Budget Rms(double rms) { return {Kind::kRms, rms}; }
  static Budget RelativeRms(double fraction) { return {Kind::kRelativeRms, fraction}; }
  static Budget Bytes(int64_t bytes) { return {Kind::kBytes, static_cast<double>(bytes)}; }
};

// How kept coefficient values are stored.
struct Quantization {
  enum class Kind : uint8_t {
    kNone,          // float32
    kBitsPerLevel,  // per tree and level, a step of max|c| / (2^(bits-1) - 1)
    kStep,          // one uniform step for every coefficient
    kAutoStep,      // a uniform step chosen from the error budget (kRms or kRelativeRms only)
  };
  Kind kind = Kind::kNone;
  int bits = 12;              // kBitsPerLevel: 8 to 16
  double step = 0.0;          // kStep: > 0, units of L
  double error_share = 0.25;  // kAutoStep: share of the squared-error budget given to rounding
};

struct EncodeOptions {
  Budget budget;
  Quantization quantization;
  // kJoint is the default: it was the smallest at equal RGB error on the RGB
  // lamp (docs/benchmarks.md, "Colour modes"). The opponent modes fall back
  // to their RGB-basis twins unless there are 3 channels.
  ColourMode colour = ColourMode::kJoint;
  // Ranking weight per coded channel: a coefficient competes with magnitude
  // |c| * weight. 1 everywhere minimises the total RMS; a chroma weight below
  // 1 spends the budget on luminance (per-channel budgets).
  std::array<double, kMaxChannels> channel_weights = {1.0, 1.0, 1.0, 1.0};
  Patch patch;
  std::string units = "cd/m^2";
  int zstd_level = 19;  // 1 to 22; entropy coding of the file sections

  // Throws nfp::Error naming the field and the broken rule.
  void Validate() const;
};

// The exact error account of an encoding (all RMS over samples x channels,
// in the input's colour space and units).
struct EncodeStats {
  int64_t coefficients = 0;          // samples x channels
  int64_t nonzero_coefficients = 0;  // what lossless keeps
  int64_t kept_coefficients = 0;     // stored values (per channel)
  int64_t nodes = 0;                 // over all trees
  double data_rms = 0.0;
  double threshold_rms = 0.0;      // from dropped coefficients alone
  double quantization_rms = 0.0;   // from rounding the kept ones alone
  double predicted_rms = 0.0;      // both, by Parseval: exact, not a bound
  double predicted_relative_rms = 0.0;  // predicted_rms / data_rms (0 when the data is 0)
  // Size of the .wlf serialization where the codec knows it: ReadWlf's input,
  // or a byte budget's trial serialization; 0 otherwise (WriteWlf returns the
  // size it wrote and leaves the field as it is).
  uint64_t file_bytes = 0;
};

// Per tree: the quantization step of each level (0 = float32 storage).
struct TreeQuantization {
  std::vector<double> level_step;
};

class CompressedLightField {
 public:
  // Encodes `field` (finite, 1 to 4 channels). Throws nfp::Error for
  // non-finite samples, invalid options, a budget that cannot be met (a byte
  // budget below the smallest file), or coefficients that overflow float.
  static CompressedLightField Encode(const LightField& field, const EncodeOptions& options);

  // Encode's second half, from the coefficients already transformed and
  // ranked: the selection by budget, quantization and trees. Encode and the
  // blockwise assembly (blockwise.h) both end here, so that they select the
  // same coefficients. Consumes `ranked`.
  static CompressedLightField FromRanked(encoding::RankedCoefficients&& ranked,
                                         const EncodeOptions& options);

  // Assembles a compressed light field from parts, as a file reader does.
  // Throws nfp::Error (section `section`) if the parts do not fit together.
  static CompressedLightField FromParts(const GridShape& shape, int channels, ColourMode colour,
                                        const Patch& patch, std::string units,
                                        std::vector<CoefficientTree> trees,
                                        std::vector<TreeQuantization> quantization,
                                        const EncodeStats& stats, const char* section);

  const GridShape& shape() const { return shape_; }
  int channels() const { return channels_; }
  ColourMode colour_mode() const { return colour_; }
  const Patch& patch() const { return patch_; }
  const std::string& units() const { return units_; }
  const std::vector<CoefficientTree>& trees() const { return trees_; }
  const std::vector<TreeQuantization>& quantization() const { return quantization_; }
  const EncodeStats& stats() const { return stats_; }
  // First coded channel of each tree.
  int tree_first_channel(size_t tree) const { return tree_first_channel_[tree]; }
  // Coded channel j = sum_i coded_from_input[j][i] * input channel i (orthonormal).
  const std::array<std::array<double, kMaxChannels>, kMaxChannels>& coded_from_input() const {
    return coded_from_input_;
  }

  // The dense light field the trees represent.
  LightField Decode() const;

  // Point evaluation in the input's colour space; see CoefficientTree::Eval.
  void Eval(const std::array<double, 4>& q, Interpolation interpolation, float* out) const;
  void EvalBatch(std::span<const float> points, Interpolation interpolation,
                 std::span<float> out) const;

  // Converts coded-channel values to input channels, in place (c values).
  void CodedToInput(float* values) const;
  void CodedToInput(double* values) const;

 private:
  void SetColourBasis();

  GridShape shape_;
  int channels_ = 1;
  ColourMode colour_ = ColourMode::kSeparate;
  Patch patch_;
  std::string units_;
  std::vector<CoefficientTree> trees_;
  std::vector<int> tree_first_channel_;
  std::vector<TreeQuantization> quantization_;
  std::array<std::array<double, kMaxChannels>, kMaxChannels> coded_from_input_{};
  EncodeStats stats_;
};

// The orthonormal luminance-opponent basis: row 0 along the luminance
// weights (so coded channel 0 times |w| is luminance Y), rows 1 and 2 two
// opponents orthogonal to it.
std::array<std::array<double, 3>, 3> LumaOpponentBasis();

}  // namespace nfp::codec
