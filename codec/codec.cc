#include "nfp/codec/codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <thread>

#include "encode_internal.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"

namespace nfp::codec {
namespace {

using encoding::Basis;
using encoding::Candidate;

Basis Identity() {
  Basis m{};
  for (int i = 0; i < kMaxChannels; ++i) m[i][i] = 1.0;
  return m;
}

// Coefficient planes of one encoding, in coded colours.
struct Coefficients {
  GridShape shape;
  int channels = 0;
  std::vector<float> planes;  // channels x samples, in-place Haar layout
};

double CandidateEnergy(const Coefficients& c, bool joint, const Candidate& k) {
  const int64_t s = c.shape.samples();
  if (!joint) {
    const double x = c.planes[k.plane * s + k.index];
    return x * x;
  }
  double e = 0.0;
  for (int ch = 0; ch < c.channels; ++ch) {
    const double x = c.planes[ch * s + k.index];
    e += x * x;
  }
  return e;
}

// The level of each in-place position, for per-level quantization.
std::vector<uint8_t> LevelOfPositions(const HaarLevels& levels) {
  const GridShape& shape = levels.shape();
  std::vector<uint8_t> level_of(static_cast<size_t>(shape.samples()), 0);
  // Positions along axis a in [count(l), 2 count(l)) belong to level l if a is active there.
  // A position's level is the finest level any of its axes places it at.
  std::array<std::vector<int>, kNumAxes> axis_level;
  for (int a = 0; a < kNumAxes; ++a) {
    axis_level[a].assign(shape.size[a], 0);
    for (int l = 0; l < levels.levels(); ++l) {
      if (!((levels.active(l) >> a) & 1u)) continue;
      for (int p = levels.count(l, a); p < 2 * levels.count(l, a); ++p) axis_level[a][p] = l;
    }
  }
  // Level l coefficients have, on every axis, position < 2 count(l) and, on
  // at least one active axis, position >= count(l): the level is the max.
  for (int l = 0; l < shape.nl(); ++l)
    for (int k = 0; k < shape.nk(); ++k)
      for (int v = 0; v < shape.nv(); ++v)
        for (int u = 0; u < shape.nu(); ++u) {
          const int level = std::max(std::max(axis_level[0][u], axis_level[1][v]),
                                     std::max(axis_level[2][k], axis_level[3][l]));
          level_of[shape.Index(u, v, k, l)] = static_cast<uint8_t>(level);
        }
  return level_of;
}

// Quantizes the kept coefficients of one tree's planes in place with the
// given per-level steps; returns the squared rounding error.
double QuantizePlanes(std::span<float> planes, int64_t samples, const std::vector<uint8_t>& level_of,
                      const std::vector<double>& step) {
  double error = 0.0;
  for (size_t i = 0; i < planes.size(); ++i) {
    const float x = planes[i];
    if (x == 0.0f) continue;
    const double s = step[level_of[static_cast<int64_t>(i) % samples]];
    if (s <= 0.0) continue;
    const float q = static_cast<float>(std::nearbyint(x / s) * s);
    error += (double{x} - q) * (double{x} - q);
    planes[i] = q;
  }
  return error;
}

// float32 holds 24 bits: a step finer than 2^-22 of a level's largest value
// would not round-trip through integers, so it is widened to that.
constexpr double kMinStepFraction = 0x1p-22;

struct Tree {
  int first_plane;
  int planes;
};

std::vector<Tree> TreeLayout(ColourMode mode, int channels) {
  std::vector<Tree> trees;
  if (IsJoint(mode)) return {{0, channels}};
  for (int c = 0; c < channels; ++c) trees.push_back({c, 1});
  return trees;
}

// Per tree and level, the largest kept |c|.
std::vector<std::vector<double>> LevelMaxima(const std::vector<float>& planes, int64_t samples,
                                             const std::vector<Tree>& trees, int n_levels,
                                             const std::vector<uint8_t>& level_of) {
  std::vector<std::vector<double>> max_abs(trees.size(), std::vector<double>(n_levels, 0.0));
  for (size_t t = 0; t < trees.size(); ++t)
    for (int p = trees[t].first_plane; p < trees[t].first_plane + trees[t].planes; ++p)
      for (int64_t i = 0; i < samples; ++i) {
        double& m = max_abs[t][level_of[i]];
        m = std::max(m, std::abs(double{planes[p * samples + i]}));
      }
  return max_abs;
}

}  // namespace

const char* ColourModeName(ColourMode mode) {
  switch (mode) {
    case ColourMode::kSeparate: return "separate";
    case ColourMode::kJoint: return "joint";
    case ColourMode::kLumaOpponent: return "opponent";
    case ColourMode::kJointOpponent: return "joint-opponent";
  }
  return "unknown";
}

ColourMode ParseColourMode(const std::string& name) {
  if (name == "separate") return ColourMode::kSeparate;
  if (name == "joint") return ColourMode::kJoint;
  if (name == "opponent") return ColourMode::kLumaOpponent;
  if (name == "joint-opponent") return ColourMode::kJointOpponent;
  throw Error({.field = "colour", .value = name, .rule = "must be separate, joint, opponent or joint-opponent"});
}

std::array<std::array<double, 3>, 3> LumaOpponentBasis() {
  const Eigen::Vector3d w(kLuminanceWeights[0], kLuminanceWeights[1], kLuminanceWeights[2]);
  const Eigen::Vector3d r0 = w.normalized();
  Eigen::Vector3d r1(1.0, 0.0, -1.0);  // red against blue
  r1 = (r1 - r1.dot(r0) * r0).normalized();
  const Eigen::Vector3d r2 = r0.cross(r1);  // green against magenta
  return {{{r0.x(), r0.y(), r0.z()}, {r1.x(), r1.y(), r1.z()}, {r2.x(), r2.y(), r2.z()}}};
}

void EncodeOptions::Validate() const {
  auto bad = [](const std::string& field, double value, const std::string& rule) {
    throw Error({.field = field, .value = std::to_string(value), .rule = rule});
  };
  const double v = budget.value;
  switch (budget.kind) {
    case Budget::Kind::kLossless: break;
    case Budget::Kind::kKeepCount:
      if (!(v >= 1.0) || v != std::floor(v) || v > 1e12) bad("budget.keep", v, "must be a whole number >= 1");
      break;
    case Budget::Kind::kRms:
      if (!std::isfinite(v) || v < 0.0) bad("budget.rms", v, "must be finite and >= 0");
      break;
    case Budget::Kind::kRelativeRms:
      if (!std::isfinite(v) || v < 0.0) bad("budget.rel_rms", v, "must be finite and >= 0");
      break;
    case Budget::Kind::kBytes:
      if (!(v >= 1.0) || v != std::floor(v) || v > 1e15) bad("budget.bytes", v, "must be a whole number >= 1");
      break;
  }
  switch (quantization.kind) {
    case Quantization::Kind::kNone: break;
    case Quantization::Kind::kBitsPerLevel:
      if (quantization.bits < 8 || quantization.bits > 16) {
        bad("quantization.bits", quantization.bits, "must be in [8, 16]");
      }
      break;
    case Quantization::Kind::kStep:
      if (!std::isfinite(quantization.step) || !(quantization.step > 0.0)) {
        bad("quantization.step", quantization.step, "must be finite and > 0");
      }
      break;
    case Quantization::Kind::kAutoStep:
      if (budget.kind != Budget::Kind::kRms && budget.kind != Budget::Kind::kRelativeRms) {
        throw Error({.field = "quantization", .value = "auto",
                     .rule = "an automatic step needs an error budget (rms or rel-rms)"});
      }
      if (!(quantization.error_share > 0.0 && quantization.error_share < 1.0)) {
        bad("quantization.error_share", quantization.error_share, "must be in (0, 1)");
      }
      break;
  }
  for (int c = 0; c < kMaxChannels; ++c) {
    if (!std::isfinite(channel_weights[c]) || !(channel_weights[c] > 0.0)) {
      bad("channel_weights[" + std::to_string(c) + "]", channel_weights[c], "must be finite and > 0");
    }
  }
  if (zstd_level < 1 || zstd_level > 22) bad("zstd_level", zstd_level, "must be in [1, 22]");
  if (units.size() > 64) throw Error({.field = "units", .value = units, .rule = "at most 64 characters"});
  ValidatePatch(patch);
}


namespace encoding {

ColourMode EffectiveColourMode(ColourMode requested, int channels) {
  if (requested == ColourMode::kLumaOpponent && channels != 3) return ColourMode::kSeparate;
  if (requested == ColourMode::kJointOpponent && channels != 3) return ColourMode::kJoint;
  return requested;
}

Basis CodedFromInput(ColourMode mode) {
  Basis m = Identity();
  if (IsOpponent(mode)) {
    const auto b = LumaOpponentBasis();
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) m[j][i] = b[j][i];
  }
  return m;
}

std::vector<double> CellEnergies(const LightField& field) {
  const GridShape& shape = field.shape();
  const int64_t cells = int64_t{shape.nu()} * shape.nv();
  std::vector<double> energy(static_cast<size_t>(cells), 0.0);
  const std::vector<float>& data = field.data();
  for (size_t i = 0; i < data.size(); ++i) energy[i % cells] += double{data[i]} * data[i];
  return energy;
}

double SpatialTreeSum(std::vector<double> values, int nu, int nv) {
  NFP_CHECK_EQ(static_cast<int64_t>(values.size()), int64_t{nu} * nv);
  while (nu > 1 || nv > 1) {
    const int su = nu > 1 ? 2 : 1, sv = nv > 1 ? 2 : 1;
    const int pu = nu / su, pv = nv / sv;
    std::vector<double> parent(static_cast<size_t>(int64_t{pu} * pv), 0.0);
    for (int y = 0; y < pv; ++y)
      for (int x = 0; x < pu; ++x) {
        double sum = 0.0;
        for (int dy = 0; dy < sv; ++dy)
          for (int dx = 0; dx < su; ++dx) sum += values[static_cast<size_t>(int64_t{sv * y + dy} * nu + su * x + dx)];
        parent[static_cast<size_t>(int64_t{y} * pu + x)] = sum;
      }
    values = std::move(parent);
    nu = pu;
    nv = pv;
  }
  return values[0];
}

void CodedHaar(const GridShape& shape, int channels, ColourMode mode, std::span<float> planes) {
  const int64_t samples = shape.samples();
  NFP_CHECK_EQ(static_cast<int64_t>(planes.size()), channels * samples);
  if (IsOpponent(mode)) {
    const Basis coded = CodedFromInput(mode);
    double in[kMaxChannels];
    for (int64_t i = 0; i < samples; ++i) {
      for (int c = 0; c < channels; ++c) in[c] = planes[c * samples + i];
      for (int j = 0; j < channels; ++j) {
        double y = 0.0;
        for (int c = 0; c < channels; ++c) y += coded[j][c] * in[c];
        planes[j * samples + i] = static_cast<float>(y);
      }
    }
  }
  for (int c = 0; c < channels; ++c) ForwardHaar(shape, planes.subspan(c * samples, samples));
  for (float x : planes) {
    if (!std::isfinite(x)) {
      throw Error({.file = "input light field",
                   .rule = "wavelet coefficients overflow float32: the samples are too large"});
    }
  }
}

}  // namespace encoding

CompressedLightField CompressedLightField::Encode(const LightField& field,
                                                  const EncodeOptions& options) {
  options.Validate();
  field.CheckFinite("input light field");
  encoding::RankedCoefficients ranked;
  ranked.shape = field.shape();
  ranked.channels = field.channels();
  ranked.colour = encoding::EffectiveColourMode(options.colour, field.channels());
  ranked.data_energy = encoding::SpatialTreeSum(encoding::CellEnergies(field), field.shape().nu(), field.shape().nv());
  ranked.planes = field.data();
  encoding::CodedHaar(ranked.shape, ranked.channels, ranked.colour, ranked.planes);
  const int64_t samples = ranked.shape.samples();
  for (int64_t i = 0; i < samples; ++i) {
    encoding::AddCandidates(ranked.planes, samples, i, i, ranked.channels, IsJoint(ranked.colour),
                            options.channel_weights, ranked.ranked, ranked.nonzero);
  }
  std::sort(ranked.ranked.begin(), ranked.ranked.end(),
            [](const encoding::Candidate& a, const encoding::Candidate& b) { return encoding::RanksBefore(a, b); });
  return FromRanked(std::move(ranked), options);
}

CompressedLightField CompressedLightField::FromRanked(encoding::RankedCoefficients&& ranked,
                                                      const EncodeOptions& options) {
  options.Validate();
  const GridShape shape = ranked.shape;
  const int channels = ranked.channels;
  const int64_t samples = shape.samples();
  const ColourMode mode = ranked.colour;
  const bool joint = IsJoint(mode);
  NFP_CHECK_EQ(static_cast<int64_t>(ranked.planes.size()), channels * samples);

  CompressedLightField out;
  out.shape_ = shape;
  out.channels_ = channels;
  out.colour_ = mode;
  out.patch_ = options.patch;
  out.units_ = options.units;
  out.SetColourBasis();

  const Coefficients coef{shape, channels, std::move(ranked.planes)};
  const std::vector<Candidate> candidates = std::move(ranked.ranked);
  const int64_t nonzero = ranked.nonzero;
  const double data_energy = ranked.data_energy;
  // tail[k] = energy of candidates k.. (the error of keeping the first k).
  std::vector<double> tail(candidates.size() + 1, 0.0);
  for (size_t k = candidates.size(); k-- > 0;) tail[k] = tail[k + 1] + CandidateEnergy(coef, joint, candidates[k]);

  const double n_values = static_cast<double>(samples) * channels;
  const double data_rms = std::sqrt(data_energy / n_values);
  const HaarLevels levels(shape);
  const std::vector<uint8_t> level_of = LevelOfPositions(levels);
  const std::vector<Tree> layout = TreeLayout(mode, channels);
  const int values_per_candidate = joint ? channels : 1;

  // Builds the encoding that keeps the first `keep` candidates, quantized.
  auto build = [&](size_t keep, double quant_energy_budget) {
    CompressedLightField result = out;
    std::vector<float> planes(coef.planes.size(), 0.0f);
    for (size_t k = 0; k < keep; ++k) {
      const Candidate& c = candidates[k];
      if (joint) {
        for (int ch = 0; ch < channels; ++ch) planes[ch * samples + c.index] = coef.planes[ch * samples + c.index];
      } else {
        planes[c.plane * samples + c.index] = coef.planes[c.plane * samples + c.index];
      }
    }
    // Per-tree, per-level steps.
    const Quantization& q = options.quantization;
    std::vector<TreeQuantization> steps(layout.size(), TreeQuantization{std::vector<double>(levels.levels(), 0.0)});
    double quant_energy = 0.0;
    if (q.kind != Quantization::Kind::kNone) {
      const auto max_abs = LevelMaxima(planes, samples, layout, levels.levels(), level_of);
      auto set_steps = [&](double uniform) {
        for (size_t t = 0; t < layout.size(); ++t)
          for (int l = 0; l < levels.levels(); ++l) {
            const double m = max_abs[t][l];
            double s = 0.0;
            if (m > 0.0) {
              s = q.kind == Quantization::Kind::kBitsPerLevel ? m / ((1 << (q.bits - 1)) - 1) : uniform;
              s = std::max(s, m * kMinStepFraction);
            }
            steps[t].level_step[l] = s;
          }
      };
      auto quantize = [&](std::vector<float>& target) {
        double e = 0.0;
        for (size_t t = 0; t < layout.size(); ++t) {
          e += QuantizePlanes(std::span<float>(target).subspan(layout[t].first_plane * samples,
                                                               layout[t].planes * samples),
                              samples, level_of, steps[t].level_step);
        }
        return e;
      };
      if (q.kind == Quantization::Kind::kAutoStep) {
        // Rounding error is about step^2 / 12 per value: start there, then
        // shrink the step until the exact error fits the budget.
        const double kept_values = std::max<double>(1.0, double(keep) * values_per_candidate);
        double step = std::sqrt(12.0 * quant_energy_budget / kept_values);
        std::vector<float> trial;
        for (int attempt = 0; attempt < 40; ++attempt) {
          trial = planes;
          if (step > 0.0) {
            set_steps(step);
            quant_energy = quantize(trial);
          } else {
            for (auto& s : steps) std::fill(s.level_step.begin(), s.level_step.end(), 0.0);
            quant_energy = 0.0;
          }
          if (quant_energy <= quant_energy_budget || step == 0.0) break;
          step *= 0.9 * std::sqrt(quant_energy_budget / quant_energy);
          if (attempt == 38) step = 0.0;  // give up on rounding: store floats
        }
        planes = std::move(trial);
      } else {
        set_steps(q.step);
        quant_energy = quantize(planes);
      }
    }
    result.trees_.clear();
    result.tree_first_channel_.clear();
    EncodeStats stats;
    for (const Tree& t : layout) {
      result.trees_.push_back(CoefficientTree::Build(
          shape, t.planes, std::span<const float>(planes).subspan(t.first_plane * samples, t.planes * samples)));
      result.tree_first_channel_.push_back(t.first_plane);
      stats.kept_coefficients += static_cast<int64_t>(result.trees_.back().slots()) * t.planes;
      stats.nodes += static_cast<int64_t>(result.trees_.back().nodes());
    }
    result.quantization_ = std::move(steps);
    stats.coefficients = static_cast<int64_t>(n_values);
    stats.nonzero_coefficients = nonzero;
    stats.data_rms = data_rms;
    stats.threshold_rms = std::sqrt(tail[keep] / n_values);
    stats.quantization_rms = std::sqrt(quant_energy / n_values);
    stats.predicted_rms = std::sqrt((tail[keep] + quant_energy) / n_values);
    stats.predicted_relative_rms = data_rms > 0.0 ? stats.predicted_rms / data_rms : 0.0;
    result.stats_ = stats;
    return result;
  };

  // Smallest count whose dropped energy fits `energy`.
  auto keep_for_energy = [&](double energy) {
    size_t lo = 0, hi = candidates.size();
    while (lo < hi) {
      const size_t mid = (lo + hi) / 2;
      if (tail[mid] <= energy) hi = mid;
      else lo = mid + 1;
    }
    return lo;
  };

  const Budget& budget = options.budget;
  const bool auto_step = options.quantization.kind == Quantization::Kind::kAutoStep;
  switch (budget.kind) {
    case Budget::Kind::kLossless:
      return build(candidates.size(), 0.0);
    case Budget::Kind::kKeepCount: {
      const size_t keep = static_cast<size_t>(std::max(1.0, std::floor(budget.value / values_per_candidate)));
      return build(std::min(keep, candidates.size()), 0.0);
    }
    case Budget::Kind::kRms:
    case Budget::Kind::kRelativeRms: {
      const double target_rms = budget.kind == Budget::Kind::kRms ? budget.value : budget.value * data_rms;
      const double energy = target_rms * target_rms * n_values;
      const double share = auto_step ? options.quantization.error_share : 0.0;
      const size_t keep = keep_for_energy(energy * (1.0 - share));
      return build(keep, energy - tail[keep]);
    }
    case Budget::Kind::kBytes: {
      // The largest count whose file fits: file size grows with the count.
      const uint64_t limit = static_cast<uint64_t>(budget.value);
      auto bytes_for = [&](size_t keep) {
        CompressedLightField trial = build(keep, 0.0);
        const uint64_t bytes = SerializeWlf(trial, options.zstd_level).size();
        trial.stats_.file_bytes = bytes;
        return std::make_pair(bytes, std::move(trial));
      };
      auto [min_bytes, smallest] = bytes_for(0);
      if (min_bytes > limit) {
        throw Error({.field = "budget.bytes", .value = std::to_string(limit),
                     .rule = "below the smallest possible file (" + std::to_string(min_bytes) + " bytes)"});
      }
      size_t lo = 0, hi = candidates.size();  // invariant: bytes_for(lo) fits
      CompressedLightField best = std::move(smallest);
      while (lo < hi) {
        const size_t mid = lo + (hi - lo + 1) / 2;
        auto [bytes, trial] = bytes_for(mid);
        if (bytes <= limit) {
          lo = mid;
          best = std::move(trial);
        } else {
          hi = mid - 1;
        }
      }
      return best;
    }
  }
  NFP_CHECK(false);
  return out;
}

void CompressedLightField::SetColourBasis() {
  coded_from_input_ = Identity();
  if (IsOpponent(colour_)) {
    const auto b = LumaOpponentBasis();
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) coded_from_input_[j][i] = b[j][i];
  }
}

CompressedLightField CompressedLightField::FromParts(const GridShape& shape, int channels,
                                                     ColourMode colour, const Patch& patch,
                                                     std::string units,
                                                     std::vector<CoefficientTree> trees,
                                                     std::vector<TreeQuantization> quantization,
                                                     const EncodeStats& stats, const char* section) {
  auto fail = [&](const std::string& rule) { throw Error({.section = section, .rule = rule}); };
  ValidateGridShape(shape);
  if (channels < 1 || channels > kMaxChannels) fail("channel count out of range");
  if (IsOpponent(colour) && channels != 3) fail("the opponent colour basis needs 3 channels");
  const std::vector<Tree> layout = TreeLayout(colour, channels);
  if (trees.size() != layout.size()) fail("tree count does not match the colour mode");
  if (quantization.size() != trees.size()) fail("one quantization table per tree is needed");
  const HaarLevels levels(shape);
  for (size_t t = 0; t < trees.size(); ++t) {
    if (trees[t].shape() != shape) fail("a tree's grid differs from the light field's");
    if (trees[t].channels() != layout[t].planes) fail("a tree's channel count does not match the colour mode");
    if (static_cast<int>(quantization[t].level_step.size()) != levels.levels()) fail("quantization table size");
    for (double s : quantization[t].level_step)
      if (!std::isfinite(s) || s < 0.0) fail("a quantization step is negative or not finite");
  }
  try {
    ValidatePatch(patch);
  } catch (const Error& e) {
    fail(e.what());
  }
  CompressedLightField out;
  out.shape_ = shape;
  out.channels_ = channels;
  out.colour_ = colour;
  out.patch_ = patch;
  out.units_ = std::move(units);
  out.trees_ = std::move(trees);
  for (const Tree& t : layout) out.tree_first_channel_.push_back(t.first_plane);
  out.quantization_ = std::move(quantization);
  out.stats_ = stats;
  out.SetColourBasis();
  return out;
}

LightField CompressedLightField::Decode() const {
  LightField coded(shape_, channels_);
  const int64_t samples = shape_.samples();
  for (size_t t = 0; t < trees_.size(); ++t) {
    std::span<float> planes = std::span<float>(coded.data()).subspan(
        tree_first_channel_[t] * samples, trees_[t].channels() * samples);
    trees_[t].Scatter(planes);
  }
  for (int c = 0; c < channels_; ++c) InverseHaar(shape_, coded.channel(c));
  if (!IsOpponent(colour_)) return coded;
  LightField out(shape_, channels_);
  double v[kMaxChannels];
  for (int64_t i = 0; i < samples; ++i) {
    for (int c = 0; c < channels_; ++c) v[c] = coded.data()[c * samples + i];
    CodedToInput(v);
    for (int c = 0; c < channels_; ++c) out.data()[c * samples + i] = static_cast<float>(v[c]);
  }
  return out;
}

void CompressedLightField::CodedToInput(double* values) const {
  if (!IsOpponent(colour_)) return;
  double in[kMaxChannels] = {0, 0, 0, 0};
  for (int i = 0; i < channels_; ++i)
    for (int j = 0; j < channels_; ++j) in[i] += coded_from_input_[j][i] * values[j];
  std::copy(in, in + channels_, values);
}

void CompressedLightField::CodedToInput(float* values) const {
  if (!IsOpponent(colour_)) return;
  double v[kMaxChannels];
  for (int c = 0; c < channels_; ++c) v[c] = values[c];
  CodedToInput(v);
  for (int c = 0; c < channels_; ++c) values[c] = static_cast<float>(v[c]);
}

void CompressedLightField::Eval(const std::array<double, 4>& q, Interpolation interpolation,
                                float* out) const {
  for (size_t t = 0; t < trees_.size(); ++t) trees_[t].Eval(q, interpolation, out + tree_first_channel_[t]);
  CodedToInput(out);
}

void CompressedLightField::EvalBatch(std::span<const float> points, Interpolation interpolation,
                                     std::span<float> out) const {
  NFP_CHECK_EQ(points.size() % 4, size_t{0});
  const size_t n = points.size() / 4;
  NFP_CHECK_EQ(out.size(), n * channels_);
  auto run = [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const std::array<double, 4> q = {points[4 * i], points[4 * i + 1], points[4 * i + 2], points[4 * i + 3]};
      Eval(q, interpolation, &out[i * channels_]);
    }
  };
  // Threads pay off only for large batches: a walk costs well under a microsecond.
  constexpr size_t kPointsPerThread = 1 << 16;
  const size_t threads = std::min<size_t>(std::max(1u, std::thread::hardware_concurrency()), n / kPointsPerThread);
  if (threads <= 1) return run(0, n);
  std::vector<std::thread> pool;
  for (size_t t = 0; t < threads; ++t) pool.emplace_back(run, n * t / threads, n * (t + 1) / threads);
  for (std::thread& thread : pool) thread.join();
}

}  // namespace nfp::codec
