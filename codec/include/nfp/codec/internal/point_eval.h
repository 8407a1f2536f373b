// Point evaluation of a grid of cell averages at q in [0, 1]^4, by the
// codec's rules, for any source of cell values: the coefficient tree
// (CoefficientTree::Eval) and dense fields (render::EvalDense) share it, so
// that a view rendered from the truth and one from a compressed file agree
// pixel for pixel where their cells agree.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "nfp/core/grid.h"

namespace nfp::codec {

enum class Interpolation {
  kNearest,       // piecewise constant: the cell the point falls in
  kQuadrilinear,  // between cell centres, clamped at the grid border
};

// Writes `channels` values for the point q (u, v, kappa, lambda) to `out`:
// NaN if any coordinate is NaN, 0 outside [0, 1]^4; kNearest takes the cell
// q falls in (1.0 in the last one), kQuadrilinear blends the 16 cells around
// q between cell centres (i + 1/2) / N, clamped at the border. `sample(index,
// values)` writes the `channels` values of the cell at `index` (grid order
// u, v, kappa, lambda) to `values`.
template <class Sample>
void EvalPoint(const GridShape& grid, int channels, const std::array<double, 4>& q, Interpolation interpolation,
               Sample&& sample, float* out) {
  for (int a = 0; a < kNumAxes; ++a) {
    if (std::isnan(q[a])) {
      std::fill(out, out + channels, std::numeric_limits<float>::quiet_NaN());
      return;
    }
    if (q[a] < 0.0 || q[a] > 1.0) {
      std::fill(out, out + channels, 0.0f);
      return;
    }
  }
  if (interpolation == Interpolation::kNearest) {
    std::array<int, 4> index{};
    for (int a = 0; a < kNumAxes; ++a) index[a] = std::min(grid.size[a] - 1, static_cast<int>(q[a] * grid.size[a]));
    sample(index, out);
    return;
  }
  std::array<int, 4> lo{}, hi{};
  std::array<double, 4> t{};
  for (int a = 0; a < kNumAxes; ++a) {
    const double x = q[a] * grid.size[a] - 0.5;
    const int i0 = static_cast<int>(std::floor(x));
    t[a] = x - i0;
    lo[a] = std::clamp(i0, 0, grid.size[a] - 1);
    hi[a] = std::clamp(i0 + 1, 0, grid.size[a] - 1);
  }
  // Corner c's weight is ((w_0 w_1) w_2) w_3, w_a = t_a where bit a of c is
  // set, else 1 - t_a: built axis by axis, each product shared by the corners
  // that extend it (28 multiplications, not 64; same operands in the same
  // order, so the same bits as a product per corner).
  std::array<double, 16> weight{};
  weight[0] = 1.0 - t[0];
  weight[1] = t[0];
  for (int a = 1, n = 2; a < kNumAxes; ++a, n *= 2) {
    for (int c = 0; c < n; ++c) {
      weight[n + c] = weight[c] * t[a];
      weight[c] = weight[c] * (1.0 - t[a]);
    }
  }
  double acc[kMaxChannels] = {0.0, 0.0, 0.0, 0.0};
  float corner_value[kMaxChannels];
  for (unsigned corner = 0; corner < 16; ++corner) {
    const double w = weight[corner];
    if (w == 0.0) continue;
    std::array<int, 4> index{};
    for (int a = 0; a < kNumAxes; ++a) index[a] = (corner >> a) & 1u ? hi[a] : lo[a];
    sample(index, corner_value);
    for (int c = 0; c < channels; ++c) acc[c] += w * corner_value[c];
  }
  for (int c = 0; c < channels; ++c) out[c] = static_cast<float>(acc[c]);
}

}  // namespace nfp::codec
