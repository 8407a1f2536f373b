#include "nfp/codec/internal/tree.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "nfp/core/error.h"

namespace nfp::codec {
namespace {

// Selectors a node at `level` may store: subsets of the active axes, with
// nu = 0 (the overall smooth coefficient) only at the root.
uint16_t AllowedValueMask(const HaarLevels& levels, int level) {
  const unsigned active = levels.active(level);
  uint16_t mask = 0;
  for (unsigned nu = 0; nu < 16; ++nu) {
    if ((nu & ~active) != 0) continue;
    if (nu == 0 && level != 0) continue;
    mask |= static_cast<uint16_t>(1u << nu);
  }
  return mask;
}

// Bits b a child mask may have at `level`: subsets of the active axes.
uint16_t AllowedChildMask(const HaarLevels& levels, int level) {
  if (level + 1 >= levels.levels()) return 0;
  const unsigned active = levels.active(level);
  uint16_t mask = 0;
  for (unsigned b = 0; b < 16; ++b)
    if ((b & ~active) == 0) mask |= static_cast<uint16_t>(1u << b);
  return mask;
}

int64_t NodeGridIndex(const HaarLevels& levels, int level, const std::array<int, 4>& m) {
  return ((int64_t{m[3]} * levels.count(level, 2) + m[2]) * levels.count(level, 1) + m[1]) *
             levels.count(level, 0) +
         m[0];
}

int64_t NodesAtLevel(const HaarLevels& levels, int level) {
  int64_t n = 1;
  for (int a = 0; a < kNumAxes; ++a) n *= levels.count(level, a);
  return n;
}

std::array<int, 4> ChildOffset(const HaarLevels& levels, int level, const std::array<int, 4>& m,
                               unsigned b) {
  const unsigned active = levels.active(level);
  std::array<int, 4> child{};
  for (int a = 0; a < kNumAxes; ++a)
    child[a] = ((active >> a) & 1u) ? 2 * m[a] + static_cast<int>((b >> a) & 1u) : m[a];
  return child;
}

template <typename Fn>
void ForEachOffset(const HaarLevels& levels, int level, Fn&& fn) {
  const int cu = levels.count(level, 0), cv = levels.count(level, 1);
  const int ck = levels.count(level, 2), cl = levels.count(level, 3);
  for (int l = 0; l < cl; ++l)
    for (int k = 0; k < ck; ++k)
      for (int v = 0; v < cv; ++v)
        for (int u = 0; u < cu; ++u) fn(std::array<int, 4>{u, v, k, l});
}

}  // namespace

CoefficientTree CoefficientTree::Build(const GridShape& shape, int channels,
                                       std::span<const float> coefficients) {
  CoefficientTree tree;
  tree.levels_ = HaarLevels(shape);
  tree.channels_ = channels;
  NFP_CHECK(channels >= 1 && channels <= kMaxChannels);
  NFP_CHECK_EQ(static_cast<int64_t>(coefficients.size()), channels * shape.samples());
  const HaarLevels& levels = tree.levels_;
  const int n_levels = levels.levels();
  const int64_t samples = shape.samples();

  auto nonzero = [&](int64_t index) {
    for (int c = 0; c < channels; ++c)
      if (coefficients[c * samples + index] != 0.0f) return true;
    return false;
  };
  auto value_mask_of = [&](int level, const std::array<int, 4>& m) {
    unsigned allowed = AllowedValueMask(levels, level), mask = 0;
    while (allowed) {
      const unsigned nu = static_cast<unsigned>(std::countr_zero(allowed));
      allowed &= allowed - 1;
      if (nonzero(levels.CoefficientIndex(level, m, nu))) mask |= 1u << nu;
    }
    return static_cast<uint16_t>(mask);
  };

  // Which subtrees hold anything, finest level first.
  std::vector<std::vector<uint8_t>> occupied(n_levels);
  for (int level = n_levels - 1; level >= 0; --level) {
    occupied[level].assign(static_cast<size_t>(NodesAtLevel(levels, level)), 0);
    const uint16_t child_bits = AllowedChildMask(levels, level);
    ForEachOffset(levels, level, [&](const std::array<int, 4>& m) {
      bool any = value_mask_of(level, m) != 0;
      for (unsigned bits = child_bits; bits && !any; bits &= bits - 1) {
        const unsigned b = static_cast<unsigned>(std::countr_zero(bits));
        any = occupied[level + 1][NodeGridIndex(levels, level + 1, ChildOffset(levels, level, m, b))];
      }
      occupied[level][NodeGridIndex(levels, level, m)] = any;
    });
  }

  // Breadth-first emission; the root is always present.
  std::vector<uint16_t> value_masks, child_masks;
  std::vector<std::array<int, 4>> offset = {{0, 0, 0, 0}};
  std::vector<uint8_t> level_of = {0};
  for (size_t i = 0; i < offset.size(); ++i) {
    const int level = level_of[i];
    const std::array<int, 4> m = offset[i];
    const uint16_t vmask = value_mask_of(level, m);
    value_masks.push_back(vmask);
    for (unsigned bits = vmask; bits; bits &= bits - 1) {
      const int64_t index = levels.CoefficientIndex(level, m, static_cast<unsigned>(std::countr_zero(bits)));
      for (int c = 0; c < channels; ++c) tree.values_.push_back(coefficients[c * samples + index]);
    }
    uint16_t cmask = 0;
    for (unsigned bits = AllowedChildMask(levels, level); bits; bits &= bits - 1) {
      const unsigned b = static_cast<unsigned>(std::countr_zero(bits));
      const std::array<int, 4> child = ChildOffset(levels, level, m, b);
      if (occupied[level + 1][NodeGridIndex(levels, level + 1, child)]) {
        cmask |= static_cast<uint16_t>(1u << b);
        offset.push_back(child);
        level_of.push_back(static_cast<uint8_t>(level + 1));
      }
    }
    child_masks.push_back(cmask);
  }
  tree.FinishIndices(value_masks, child_masks);
  return tree;
}

CoefficientTree CoefficientTree::FromMasks(const GridShape& shape, int channels,
                                           std::vector<uint16_t> value_masks,
                                           std::span<const uint16_t> child_masks,
                                           std::vector<float> values, const char* section) {
  auto fail = [&](const std::string& rule) -> void {
    throw Error({.section = section, .rule = rule});
  };
  CoefficientTree tree;
  tree.levels_ = HaarLevels(shape);
  tree.channels_ = channels;
  if (channels < 1 || channels > kMaxChannels) fail("channel count out of range");
  const HaarLevels& levels = tree.levels_;
  const size_t n = value_masks.size();
  if (n == 0) fail("a tree needs at least its root node");
  if (static_cast<int64_t>(n) > shape.samples()) fail("more nodes than the grid has samples");

  std::vector<uint16_t> all_child_masks(n, 0);
  tree.node_level_.assign(n, 0);
  size_t next_child = 1, next_internal = 0;
  uint64_t slots = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i >= next_child) fail("node " + std::to_string(i) + " is not the child of any node");
    const int level = tree.node_level_[i];
    if (value_masks[i] & ~AllowedValueMask(levels, level)) {
      fail("node " + std::to_string(i) + " stores a selector its level does not have");
    }
    slots += static_cast<unsigned>(std::popcount(value_masks[i]));
    if (level + 1 < levels.levels()) {
      if (next_internal >= child_masks.size()) fail("fewer child masks than inner nodes");
      const uint16_t cmask = child_masks[next_internal++];
      if (cmask & ~AllowedChildMask(levels, level)) {
        fail("node " + std::to_string(i) + " has a child its level cannot have");
      }
      all_child_masks[i] = cmask;
      const size_t kids = static_cast<size_t>(std::popcount(cmask));
      if (next_child + kids > n) fail("child masks name more nodes than the tree has");
      for (size_t c = 0; c < kids; ++c) tree.node_level_[next_child + c] = static_cast<uint8_t>(level + 1);
      next_child += kids;
    }
  }
  if (next_child != n) fail("node count does not match the child masks");
  if (next_internal != child_masks.size()) fail("more child masks than inner nodes");
  if (values.size() != slots * static_cast<uint64_t>(channels)) {
    fail("value count " + std::to_string(values.size()) + " does not match the value masks (" +
         std::to_string(slots * channels) + ")");
  }
  for (float x : values)
    if (!std::isfinite(x)) fail("a coefficient is NaN or Inf");
  tree.values_ = std::move(values);
  tree.FinishIndices(value_masks, all_child_masks);
  return tree;
}

void CoefficientTree::FinishIndices(std::span<const uint16_t> value_masks,
                                    std::span<const uint16_t> child_masks) {
  const size_t n = value_masks.size();
  NFP_CHECK_EQ(child_masks.size(), n);
  nodes_.assign(n, Node{});
  node_level_.resize(n);
  uint32_t next_child = 1, next_value = 0;
  for (size_t i = 0; i < n; ++i) {
    nodes_[i] = {value_masks[i], child_masks[i], next_child, next_value};
    next_value += static_cast<uint32_t>(std::popcount(value_masks[i]));
    const uint32_t kids = static_cast<uint32_t>(std::popcount(child_masks[i]));
    for (uint32_t c = 0; c < kids; ++c) node_level_[next_child + c] = static_cast<uint8_t>(node_level_[i] + 1);
    next_child += kids;
  }
  // Per-level constants of the walk.
  for (int level = 0; level < levels_.levels(); ++level) {
    for (int a = 0; a < kNumAxes; ++a) {
      half_shift_[level][a] =
          ((levels_.active(level) >> a) & 1u) ? levels_.shift(level, a) - 1 : kInactive;
      // kInactive shifts every index (< 2^kMaxAxisLog2) down to 0: no branch in the walk.
    }
  }
}

void CoefficientTree::Scatter(std::span<float> coefficients) const {
  const int64_t samples = shape().samples();
  NFP_CHECK_EQ(static_cast<int64_t>(coefficients.size()), channels_ * samples);
  std::fill(coefficients.begin(), coefficients.end(), 0.0f);
  ForEachNode([&](size_t node, int level, const std::array<int, 4>& m) {
    uint32_t slot = nodes_[node].first_value;
    for (unsigned bits = nodes_[node].value_mask; bits; bits &= bits - 1, ++slot) {
      const int64_t index = levels_.CoefficientIndex(level, m, static_cast<unsigned>(std::countr_zero(bits)));
      for (int c = 0; c < channels_; ++c) coefficients[c * samples + index] = values_[slot * channels_ + c];
    }
  });
}

void CoefficientTree::EvalSample(const std::array<int, 4>& index, float* out) const {
  double acc[kMaxChannels] = {0.0, 0.0, 0.0, 0.0};
  uint32_t node = 0;
  for (int level = 0;; ++level) {
    unsigned half = 0;
    for (int a = 0; a < kNumAxes; ++a) half |= static_cast<unsigned>((index[a] >> half_shift_[level][a]) & 1) << a;
    const Node& record = nodes_[node];
    const double scale = levels_.basis_scale(level);
    uint32_t slot = record.first_value;
    for (unsigned bits = record.value_mask; bits; bits &= bits - 1, ++slot) {
      const unsigned nu = static_cast<unsigned>(std::countr_zero(bits));
      const double signed_scale = (std::popcount(nu & half) & 1) ? -scale : scale;
      const float* v = &values_[static_cast<size_t>(slot) * channels_];
      for (int c = 0; c < channels_; ++c) acc[c] += signed_scale * v[c];
    }
    const unsigned cmask = record.child_mask;
    if (!((cmask >> half) & 1u)) break;
    node = record.first_child + static_cast<uint32_t>(std::popcount(cmask & ((1u << half) - 1u)));
  }
  for (int c = 0; c < channels_; ++c) out[c] = static_cast<float>(acc[c]);
}

void CoefficientTree::Eval(const std::array<double, 4>& q, Interpolation interpolation,
                           float* out) const {
  EvalPoint(shape(), channels_, q, interpolation,
            [this](const std::array<int, 4>& index, float* values) { EvalSample(index, values); }, out);
}

void CoefficientTree::EvalBatch(std::span<const float> points, Interpolation interpolation,
                                std::span<float> out) const {
  NFP_CHECK_EQ(points.size() % 4, size_t{0});
  const size_t n = points.size() / 4;
  NFP_CHECK_EQ(out.size(), n * channels_);
  if (interpolation != Interpolation::kNearest) {
    for (size_t i = 0; i < n; ++i) {
      const std::array<double, 4> q = {points[4 * i], points[4 * i + 1], points[4 * i + 2], points[4 * i + 3]};
      Eval(q, interpolation, &out[i * channels_]);
    }
    return;
  }
  for (size_t begin = 0; begin < n; begin += kWalkGroup) {
    const size_t count = std::min(kWalkGroup, n - begin);
    const std::span<const float> p = points.subspan(4 * begin);
    const std::span<float> o = out.subspan(begin * channels_);
    switch (channels_) {
      case 1: EvalGroup<1>(p, count, o); break;
      case 2: EvalGroup<2>(p, count, o); break;
      case 3: EvalGroup<3>(p, count, o); break;
      default: EvalGroup<4>(p, count, o); break;
    }
  }
}

// Walks up to kWalkGroup points down the tree in lockstep, one level at a
// time. Once the tree outgrows the caches every level of a walk is a cache
// miss on the node and another on its values; interleaving independent walks
// and prefetching each walker's next node and values overlaps those misses.
template <int kChannels>
void CoefficientTree::EvalGroup(std::span<const float> points, size_t count, std::span<float> out) const {
  static_assert(kChannels >= 1 && kChannels <= kMaxChannels);
  struct Walker {
    uint32_t node;
    std::array<int, 4> index;
    double acc[kChannels];
  };
  std::array<Walker, kWalkGroup> walkers;
  std::array<uint32_t, kWalkGroup> live;  // indices into walkers still walking
  size_t n_live = 0;
  const GridShape& grid = shape();
  for (size_t i = 0; i < count; ++i) {
    const float* q = &points[4 * i];
    float* o = &out[i * kChannels];
    bool nan = false, outside = false;
    for (int a = 0; a < kNumAxes; ++a) {
      nan |= std::isnan(q[a]);
      outside |= !(q[a] >= 0.0f && q[a] <= 1.0f);
    }
    if (nan || outside) {
      std::fill(o, o + kChannels, nan ? std::numeric_limits<float>::quiet_NaN() : 0.0f);
      continue;
    }
    Walker& w = walkers[i];
    w.node = 0;
    for (int a = 0; a < kNumAxes; ++a)
      w.index[a] = std::min(grid.size[a] - 1, static_cast<int>(double{q[a]} * grid.size[a]));
    std::fill(w.acc, w.acc + kChannels, 0.0);
    live[n_live++] = static_cast<uint32_t>(i);
  }
  for (int level = 0; n_live > 0; ++level) {
    const double scale = levels_.basis_scale(level);
    for (size_t k = 0; k < n_live; ++k) __builtin_prefetch(&values_[size_t{nodes_[walkers[live[k]].node].first_value} * kChannels]);
    size_t still = 0;
    for (size_t k = 0; k < n_live; ++k) {
      Walker& w = walkers[live[k]];
      const Node& record = nodes_[w.node];
      unsigned half = 0;
      for (int a = 0; a < kNumAxes; ++a) half |= static_cast<unsigned>((w.index[a] >> half_shift_[level][a]) & 1) << a;
      uint32_t slot = record.first_value;
      for (unsigned bits = record.value_mask; bits; bits &= bits - 1, ++slot) {
        const unsigned nu = static_cast<unsigned>(std::countr_zero(bits));
        const double signed_scale = (std::popcount(nu & half) & 1) ? -scale : scale;
        const float* v = &values_[static_cast<size_t>(slot) * kChannels];
        for (int c = 0; c < kChannels; ++c) w.acc[c] += signed_scale * v[c];
      }
      const unsigned cmask = record.child_mask;
      if ((cmask >> half) & 1u) {
        w.node = record.first_child + static_cast<uint32_t>(std::popcount(cmask & ((1u << half) - 1u)));
        __builtin_prefetch(&nodes_[w.node]);
        live[still++] = live[k];
      } else {
        float* o = &out[live[k] * kChannels];
        for (int c = 0; c < kChannels; ++c) o[c] = static_cast<float>(w.acc[c]);
      }
    }
    n_live = still;
  }
}

}  // namespace nfp::codec
