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
//
// internal/: the codec's own parts (tree.h, haar.h, point_eval.h), as zfp
// keeps include/zfp/internal/. Include "nfp/codec/codec.h"; the trees reach
// users only through CompressedLightField::trees().
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "nfp/codec/internal/haar.h"
#include "nfp/codec/internal/point_eval.h"

namespace nfp::codec {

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
  size_t nodes() const { return nodes_.size(); }
  size_t slots() const { return values_.size() / channels_; }  // stored (level, m, nu)

  // One record per node, so that a walk touches one cache line per level.
  struct Node {
    uint16_t value_mask;   // bit nu: selector nu is stored
    uint16_t child_mask;   // bit b: child (level + 1, 2 m + b) exists; 0 at the finest level
    uint32_t first_child;  // index of the first child (valid when child_mask != 0)
    uint32_t first_value;  // slot index of the first stored value
    bool operator==(const Node&) const = default;
  };
  std::span<const Node> node_records() const { return nodes_; }
  uint16_t value_mask(size_t node) const { return nodes_[node].value_mask; }
  uint16_t child_mask(size_t node) const { return nodes_[node].child_mask; }
  uint32_t first_child(size_t node) const { return nodes_[node].first_child; }
  uint32_t first_value(size_t node) const { return nodes_[node].first_value; }
  int node_level(size_t node) const { return node_level_[node]; }
  std::span<const float> values() const { return values_; }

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
  static constexpr size_t kWalkGroup = 32;
  template <int kChannels>
  void EvalGroup(std::span<const float> points, size_t count, std::span<float> out) const;
  // Fills the records from the masks, breadth-first.
  void FinishIndices(std::span<const uint16_t> value_masks, std::span<const uint16_t> child_masks);

  HaarLevels levels_{GridShape{}};
  int channels_ = 1;
  std::vector<Node> nodes_;
  std::vector<uint8_t> node_level_;
  std::vector<float> values_;          // slots() * channels, slot-major
  // Per level and axis: which bit of a sample index picks the half of a
  // node's support, or kInactive where the axis does not split.
  static constexpr int kInactive = 31;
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
    unsigned mask = nodes_[i].child_mask;
    uint32_t child = nodes_[i].first_child;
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
