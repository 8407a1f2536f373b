// What CompressedLightField::Encode and the blockwise encode (blockwise.h)
// share: the candidates for keeping, their ranking, and the field's energy
// summed in an order that spatial blocks can reproduce. Private to codec/.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "nfp/codec/codec.h"

namespace nfp::codec::encoding {

using Basis = std::array<std::array<double, kMaxChannels>, kMaxChannels>;

ColourMode EffectiveColourMode(ColourMode requested, int channels);
// The coded colours' rows (identity unless an opponent mode).
Basis CodedFromInput(ColourMode mode);

// A candidate for keeping: one scalar (separate trees) or one slot of all
// channels (joint tree), ranked by weighted magnitude.
struct Candidate {
  float key;
  uint32_t plane;  // channel, or 0 for a joint slot
  int64_t index;   // position in the whole grid's in-place layout
};

// Largest (weighted) magnitudes first; ties by position so the order is
// total: any split of the candidates, each part ranked, merges to one order.
inline bool RanksBefore(const Candidate& a, const Candidate& b) {
  if (a.key != b.key) return a.key > b.key;
  if (a.index != b.index) return a.index < b.index;
  return a.plane < b.plane;
}

// Appends the candidates of the coefficient at `at` of `planes` (channel c at
// planes[c * stride + at]), whose whole-grid position is `index`, and counts
// its non-zero scalars.
inline void AddCandidates(std::span<const float> planes, int64_t stride, int64_t at, int64_t index,
                          int channels, bool joint, const std::array<double, kMaxChannels>& weights,
                          std::vector<Candidate>& out, int64_t& nonzero) {
  if (joint) {
    double key2 = 0.0;
    bool any = false;
    for (int c = 0; c < channels; ++c) {
      const float x = planes[c * stride + at];
      const double w = x * weights[c];
      key2 += w * w;
      any |= (x != 0.0f);
      nonzero += (x != 0.0f);
    }
    if (any) out.push_back({static_cast<float>(std::sqrt(key2)), 0, index});
    return;
  }
  for (int c = 0; c < channels; ++c) {
    const float x = planes[c * stride + at];
    if (x == 0.0f) continue;
    ++nonzero;
    out.push_back({static_cast<float>(std::abs(x) * weights[c]), static_cast<uint32_t>(c), index});
  }
}

// The squared samples of a field summed per spatial cell (channels, then
// lambda, then kappa, in memory order): nu x nv partial sums.
std::vector<double> CellEnergies(const LightField& field);

// Sums nu x nv values (powers of two) up a fixed spatial tree: each step
// halves every axis still longer than 1, a parent the sum of its 2 or 4
// children in order (u first). A block of min(N, 2^j) cells per axis at
// multiples of that is one node of the tree, so summing each block and then
// the blocks' sums (as an nu / bu x nv / bv array) gives the same double,
// bit for bit, as summing the whole grid.
double SpatialTreeSum(std::vector<double> values, int nu, int nv);

// A light field's Haar coefficients in coded colours, ranked, as
// CompressedLightField::FromRanked takes them.
struct RankedCoefficients {
  GridShape shape;
  int channels = 0;
  ColourMode colour = ColourMode::kSeparate;  // effective
  std::vector<float> planes;                  // channels x samples, in-place Haar layout
  std::vector<Candidate> ranked;              // every non-zero candidate, RanksBefore order
  int64_t nonzero = 0;                        // non-zero scalars
  double data_energy = 0.0;                   // sum of the input's squares, SpatialTreeSum order
};

// Converts `planes` (channels x stride) to coded colours in place, then
// transforms each channel plane of `shape` (stride samples); throws
// nfp::Error if a coefficient overflows float.
void CodedHaar(const GridShape& shape, int channels, ColourMode mode, std::span<float> planes);

}  // namespace nfp::codec::encoding
