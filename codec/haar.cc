#include "nfp/codec/internal/haar.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::codec {

HaarLevels::HaarLevels(const GridShape& shape) : shape_(shape) {
  ValidateGridShape(shape);
  log2_ = shape.log2();
  const int j = *std::max_element(log2_.begin(), log2_.end());
  levels_ = std::max(1, j);
  for (int level = 0; level < levels_; ++level) {
    int total_shift = 0;
    uint8_t active = 0;
    for (int a = 0; a < kNumAxes; ++a) {
      shift_[level][a] = std::min(log2_[a], j - level);
      if (j > 0 && log2_[a] >= j - level) active |= static_cast<uint8_t>(1u << a);
      total_shift += shift_[level][a];
    }
    active_[level] = active;
    basis_scale_[level] = std::pow(2.0, -0.5 * total_shift);
  }
}

int64_t HaarLevels::CoefficientIndex(int level, const std::array<int, 4>& m, unsigned nu) const {
  std::array<int, 4> p{};
  for (int a = 0; a < kNumAxes; ++a) p[a] = m[a] + (((nu >> a) & 1u) ? count(level, a) : 0);
  return shape_.Index(p[0], p[1], p[2], p[3]);
}

namespace {

// One step of the transform at `level`. The step works on the box
// [0, 2 count) along active axes ([0, 1) along the others): forward, it turns
// the interleaved smooth samples of the box into the pyramid layout; inverse,
// the reverse. The 2-point Haar matrix is its own inverse, so both directions
// share the butterfly.
void HaarStep(const HaarLevels& levels, int level, bool forward, std::span<float> data,
              std::vector<float>& box) {
  const GridShape& shape = levels.shape();
  const unsigned active = levels.active(level);
  std::array<int, 4> c{}, b{};
  for (int a = 0; a < kNumAxes; ++a) {
    c[a] = levels.count(level, a);
    b[a] = ((active >> a) & 1u) ? 2 * c[a] : 1;
  }
  box.resize(static_cast<size_t>(int64_t{b[0]} * b[1] * b[2] * b[3]));
  auto box_index = [&](int u, int v, int k, int l) {
    return ((int64_t{l} * b[2] + k) * b[1] + v) * b[0] + u;
  };
  auto copy_rows = [&](bool to_box) {
    for (int l = 0; l < b[3]; ++l)
      for (int k = 0; k < b[2]; ++k)
        for (int v = 0; v < b[1]; ++v) {
          float* in_data = &data[shape.Index(0, v, k, l)];
          float* in_box = &box[box_index(0, v, k, l)];
          if (to_box) std::copy(in_data, in_data + b[0], in_box);
          else std::copy(in_box, in_box + b[0], in_data);
        }
  };

  // The subsets of the active axes: the corners of a block, or the selectors nu.
  std::array<unsigned, 16> subsets{};
  std::array<int64_t, 16> interleaved{}, pyramid{};
  int n = 0;
  for (unsigned s = 0; s < 16; ++s) {
    if (s & ~active) continue;
    std::array<int, 4> o{}, p{};
    for (int a = 0; a < kNumAxes; ++a) {
      o[a] = (s >> a) & 1u;
      p[a] = o[a] * c[a];
    }
    subsets[n] = s;
    interleaved[n] = box_index(o[0], o[1], o[2], o[3]);
    pyramid[n] = shape.Index(p[0], p[1], p[2], p[3]);
    ++n;
  }

  if (forward) copy_rows(true);
  constexpr double kInvSqrt2 = 1.0 / std::numbers::sqrt2;
  std::array<double, 16> x{};
  for (int ml = 0; ml < c[3]; ++ml)
    for (int mk = 0; mk < c[2]; ++mk)
      for (int mv = 0; mv < c[1]; ++mv)
        for (int mu = 0; mu < c[0]; ++mu) {
          const int64_t at_box = box_index((active & 1u) ? 2 * mu : 0, (active & 2u) ? 2 * mv : 0,
                                           (active & 4u) ? 2 * mk : 0, (active & 8u) ? 2 * ml : 0);
          const int64_t at_data = shape.Index(mu, mv, mk, ml);
          for (int i = 0; i < n; ++i)
            x[subsets[i]] = forward ? box[at_box + interleaved[i]] : data[at_data + pyramid[i]];
          for (int a = 0; a < kNumAxes; ++a) {
            const unsigned bit = 1u << a;
            if (!(active & bit)) continue;
            for (int i = 0; i < n; ++i) {
              const unsigned s = subsets[i];
              if (s & bit) continue;
              const double p = x[s], q = x[s | bit];
              x[s] = (p + q) * kInvSqrt2;
              x[s | bit] = (p - q) * kInvSqrt2;
            }
          }
          for (int i = 0; i < n; ++i) {
            const float value = static_cast<float>(x[subsets[i]]);
            if (forward) data[at_data + pyramid[i]] = value;
            else box[at_box + interleaved[i]] = value;
          }
        }
  if (!forward) copy_rows(false);
}

void CheckSize(const GridShape& shape, std::span<float> data) {
  NFP_CHECK_EQ(static_cast<int64_t>(data.size()), shape.samples());
}

}  // namespace

void ForwardHaar(const GridShape& shape, std::span<float> data) {
  CheckSize(shape, data);
  const HaarLevels levels(shape);
  if (shape.samples() == 1) return;
  std::vector<float> box;
  for (int level = levels.levels() - 1; level >= 0; --level) HaarStep(levels, level, true, data, box);
}

void InverseHaar(const GridShape& shape, std::span<float> data) {
  CheckSize(shape, data);
  const HaarLevels levels(shape);
  if (shape.samples() == 1) return;
  std::vector<float> box;
  for (int level = 0; level < levels.levels(); ++level) HaarStep(levels, level, false, data, box);
}

}  // namespace nfp::codec
