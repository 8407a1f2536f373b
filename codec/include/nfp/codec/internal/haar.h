// The 4D non-standard orthonormal Haar transform (Lalonde & Fournier 1999, 3.3).
//
// At each step every 2x2x2x2 block of the current smooth array becomes one
// smooth coefficient and 15 details, the tensor product of the 1D pair
// (a + b) / sqrt(2), (a - b) / sqrt(2) on each axis. An axis that has reached
// size 1 stops taking part, so unequal power-of-two sizes work: the smaller
// axes take part only in the finest steps.
//
// Tree levels count from the coarsest: level 0 holds the root (its selector
// nu = 0 slot is the overall smooth coefficient), level J - 1 the finest
// details, J = max log2(N_axis). A coefficient is addressed by
// (level, m_u, m_v, m_k, m_l, nu); bit a of nu says axis a carries the
// wavelet. The transform is in place, in the usual pyramid layout: the
// coefficient sits at position m_a + nu_a * count_a(level) on each axis.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "nfp/core/grid.h"

namespace nfp::codec {

class HaarLevels {
 public:
  explicit HaarLevels(const GridShape& shape);

  const GridShape& shape() const { return shape_; }
  // Number of node levels: max(1, J).
  int levels() const { return levels_; }
  // Bit a set iff axis a is split at `level` (its details carry a wavelet there).
  uint8_t active(int level) const { return active_[level]; }
  // log2 of a level-`level` node's support width along `axis`, in samples.
  int shift(int level, int axis) const { return shift_[level][axis]; }
  // Nodes along `axis` at `level`.
  int count(int level, int axis) const { return 1 << (log2_[axis] - shift_[level][axis]); }
  // 1 / sqrt(samples in the support of a level-`level` basis function).
  double basis_scale(int level) const { return basis_scale_[level]; }
  // Position of coefficient (level, m, nu) in the in-place layout.
  int64_t CoefficientIndex(int level, const std::array<int, 4>& m, unsigned nu) const;

 private:
  GridShape shape_;
  std::array<int, 4> log2_{};
  int levels_ = 1;
  std::array<uint8_t, kMaxAxisLog2 + 1> active_{};
  std::array<std::array<int, 4>, kMaxAxisLog2 + 1> shift_{};
  std::array<double, kMaxAxisLog2 + 1> basis_scale_{};
};

// In-place forward transform of one channel (`data.size() == shape.samples()`).
// Butterflies are computed in double; storage stays float.
void ForwardHaar(const GridShape& shape, std::span<float> data);
// In-place inverse of ForwardHaar.
void InverseHaar(const GridShape& shape, std::span<float> data);

}  // namespace nfp::codec
