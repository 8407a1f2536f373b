// Radiance of one direction from a grid of direction-cell averages, as the
// far-field and illuminance code both read it: bilinear between cell
// centres in Nusselt coordinates, each cell weighted by its share inside the
// direction disk, so that a rim cell (its average includes the zero outside
// the disk) reads as the mean over its inside part.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "nfp/core/patch.h"

namespace nfp::photometry::internal {

// Share of each of the nk x nl cells inside the disk, l * nk + k. 64^2
// points a cell put each share within about 1/64 of the rim's length in it.
inline std::vector<double> CellCoverage(int nk, int nl) {
  std::vector<double> out(static_cast<size_t>(nk) * nl);
  for (int l = 0; l < nl; ++l)
    for (int k = 0; k < nk; ++k)
      out[static_cast<size_t>(l) * nk + k] = DiskCoverage(double(k) / nk, double(k + 1) / nk, double(l) / nl,
                                                          double(l + 1) / nl, 64);
  return out;
}

// `values` and `coverage` are nk x nl, l * nk + k; 0 where no covered cell
// is near.
inline double LookupDirection(const double* values, const double* coverage, int nk, int nl, double kappa,
                              double lambda) {
  const double x = kappa * nk - 0.5, y = lambda * nl - 0.5;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double tx = x - x0, ty = y - y0;
  double num = 0.0, den = 0.0;
  for (int dy = 0; dy <= 1; ++dy)
    for (int dx = 0; dx <= 1; ++dx) {
      const int k = std::clamp(x0 + dx, 0, nk - 1), l = std::clamp(y0 + dy, 0, nl - 1);
      const double w = (dx ? tx : 1.0 - tx) * (dy ? ty : 1.0 - ty);
      const size_t i = static_cast<size_t>(l) * nk + k;
      num += w * values[i];
      den += w * coverage[i];
    }
  return den > 0.0 ? num / den : 0.0;
}

}  // namespace nfp::photometry::internal
