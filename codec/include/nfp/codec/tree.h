// The Wavelet Coefficient Tree (Lalonde & Fournier 1999, 3.5 and 3.6).
//
// A sparse 16-ary tree over the non-standard Haar coefficients of one or more
// channels. Node (level, m) holds the non-zero coefficients with those
// indices under a 16-bit value mask (bit nu set: selector nu is stored), and
// a 16-bit child mask of its non-empty subtrees (bit b: the child at
// (level + 1, 2 m + b)). Nodes are in breadth-first order in flat arrays;
// a node's children are contiguous, so one index finds them and a child's
// rank is a popcount. Values are packed: `channels` floats per stored slot.
// The root's nu = 0 slot is the overall smooth coefficient.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "nfp/codec/haar.h"

namespace nfp::codec {

enum class Interpolation {
  kNearest,       // piecewise constant: the cell the point falls in
  kQuadrilinear,  // between cell centres, clamped at the grid border
};

class CoefficientTree {
 public:
  // Builds the tree of `channels` planes of in-place Haar coefficients
  // (`coefficients.size() == channels * shape.samples()`, planar). A slot is
  // stored where any channel is non-zero.
  static CoefficientTree Build(const GridShape& shape, int channels,
                               std::span<const float> coefficients);

  // Rebuilds a tree from its masks and values (as a file stores them), in
  // breadth-first order; `child_masks` has one entry per node above the
  // finest level. Throws nfp::Error (section `section`) if they do not form
  // a valid tree for `shape`.
  static CoefficientTree FromMasks(const GridShape& shape, int channels,
                                   std::vector<uint16_t> value_masks,
                                   std::span<const uint16_t> child_masks, std::vector<float> values,
                                   const char* section);

  const GridShape& shape() const { return levels_.shape(); }
  const HaarLevels& levels() const { return levels_; }
  int channels() const { return channels_; }
  size_t nodes() const { return value_mask_.size(); }
  size_t slots() const { return values_.size() / channels_; }  // stored (level, m, nu)

  std::span<const uint16_t> value_masks() const { return value_mask_; }
  std::span<const uint16_t> child_masks() const { return child_mask_; }
  std::span<const uint32_t> first_child() const { return first_child_; }
  std::span<const uint32_t> first_value() const { return first_value_; }
  std::span<const float> values() const { return values_; }
  std::span<const uint8_t> node_levels() const { return node_level_; }

  // Visits every node breadth-first: fn(node, level, m).
  template <typename Fn>
  void ForEachNode(Fn&& fn) const;

  // Writes the stored coefficients into `coefficients` (planar, zero
  // elsewhere), the inverse of Build.
  void Scatter(std::span<float> coefficients) const;

  // The cell average of sample (i_u, i_v, i_k, i_l) into out[0..channels).
  // One root-to-leaf walk: O(levels).
  void EvalSample(const std::array<int, 4>& index, float* out) const;

  // The light field at q in [0, 1]^4 (u, v, kappa, lambda); 1.0 falls in the
  // last cell. Outside [0, 1]^4 the result is 0; a NaN coordinate gives NaN.
  void Eval(const std::array<double, 4>& q, Interpolation interpolation, float* out) const;

  // Eval for each of `points` (rows of 4), out has points.size() / 4 * channels values.
  void EvalBatch(std::span<const float> points, Interpolation interpolation,
                 std::span<float> out) const;

 private:
  void FinishIndices();

  HaarLevels levels_{GridShape{}};
  int channels_ = 1;
  std::vector<uint16_t> value_mask_;
  std::vector<uint16_t> child_mask_;   // one per node; 0 for nodes at the finest level
  std::vector<uint32_t> first_child_;  // index of the first child (valid when child_mask_ != 0)
  std::vector<uint32_t> first_value_;  // slot index of the first stored value
  std::vector<uint8_t> node_level_;
  std::vector<float> values_;          // slots() * channels, slot-major
  // Per level and axis: which bit of a sample index picks the half of a
  // node's support, or kInactive where the axis does not split.
  static constexpr int kInactive = -1;
  std::array<std::array<int, 4>, kMaxAxisLog2 + 1> half_shift_{};
};

template <typename Fn>
void CoefficientTree::ForEachNode(Fn&& fn) const {
  // Offsets are recomputed from the parents: the tree stores none.
  std::vector<std::array<int, 4>> m(nodes());
  m[0] = {0, 0, 0, 0};
  for (size_t i = 0; i < nodes(); ++i) {
    const int level = node_level_[i];
    fn(i, level, m[i]);
    unsigned mask = child_mask_[i];
    uint32_t child = first_child_[i];
    const unsigned active = levels_.active(level);
    while (mask) {
      const unsigned b = static_cast<unsigned>(__builtin_ctz(mask));
      mask &= mask - 1;
      for (int a = 0; a < kNumAxes; ++a)
        m[child][a] = ((active >> a) & 1u) ? 2 * m[i][a] + static_cast<int>((b >> a) & 1u) : m[i][a];
      ++child;
    }
  }
}

}  // namespace nfp::codec
