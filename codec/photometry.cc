#include "nfp/codec/photometry.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace nfp::codec {
namespace {

constexpr unsigned kSpatialAxes = (1u << kAxisU) | (1u << kAxisV);

// The (u, v)-mean of one tree over the (kappa, lambda) cells, coded colours.
// Each level adds its (u, v)-smooth values, weighted by the share of the
// patch its node covers, into an image at the resolution of its sub-cells;
// the levels are then summed from coarse to fine.
std::vector<double> TreeSpatialMean(const CoefficientTree& tree) {
  const HaarLevels& levels = tree.levels();
  const auto log2 = tree.shape().log2();
  const int j = *std::max_element(log2.begin(), log2.end());
  const int n_levels = levels.levels();
  const int channels = tree.channels();
  const double patch_samples = double(tree.shape().nu()) * tree.shape().nv();
  // Sub-cell grid of `level` along axis a: 2^(log2 - min(log2, J - level - 1)).
  auto cells = [&](int level, int a) { return 1 << (log2[a] - std::min(log2[a], std::max(0, j - level - 1))); };
  std::vector<std::vector<double>> pyramid(n_levels);
  for (int l = 0; l < n_levels; ++l)
    pyramid[l].assign(static_cast<size_t>(cells(l, kAxisKappa)) * cells(l, kAxisLambda) * channels, 0.0);

  tree.ForEachNode([&](size_t node, int level, const std::array<int, 4>& m) {
    const unsigned active = levels.active(level);
    const double weight = levels.basis_scale(level) *
                          std::ldexp(1.0, levels.shift(level, kAxisU) + levels.shift(level, kAxisV)) /
                          patch_samples;
    const int width = cells(level, kAxisKappa);
    const bool split_k = (active >> kAxisKappa) & 1u, split_l = (active >> kAxisLambda) & 1u;
    uint32_t slot = tree.first_value(node);
    for (unsigned bits = tree.value_mask(node); bits; bits &= bits - 1, ++slot) {
      const unsigned nu = static_cast<unsigned>(std::countr_zero(bits));
      if (nu & kSpatialAxes) continue;
      const float* x = &tree.values()[static_cast<size_t>(slot) * channels];
      for (int hl = 0; hl <= int(split_l); ++hl)
        for (int hk = 0; hk <= int(split_k); ++hk) {
          const unsigned half = (unsigned(hk) << kAxisKappa) | (unsigned(hl) << kAxisLambda);
          const double s = (std::popcount(nu & half) & 1) ? -weight : weight;
          const int ck = split_k ? 2 * m[kAxisKappa] + hk : m[kAxisKappa];
          const int cl = split_l ? 2 * m[kAxisLambda] + hl : m[kAxisLambda];
          double* p = &pyramid[level][(static_cast<size_t>(cl) * width + ck) * channels];
          for (int c = 0; c < channels; ++c) p[c] += s * x[c];
        }
    }
  });
  for (int l = 0; l + 1 < n_levels; ++l) {
    const int wk = cells(l, kAxisKappa), wl = cells(l, kAxisLambda);
    const int fk = cells(l + 1, kAxisKappa), fl = cells(l + 1, kAxisLambda);
    for (int y = 0; y < fl; ++y)
      for (int x = 0; x < fk; ++x)
        for (int c = 0; c < channels; ++c) {
          const int px = x * wk / fk, py = y * wl / fl;
          pyramid[l + 1][(static_cast<size_t>(y) * fk + x) * channels + c] +=
              pyramid[l][(static_cast<size_t>(py) * wk + px) * channels + c];
        }
  }
  return pyramid.back();
}

}  // namespace

Flux TotalFlux(const CompressedLightField& field) {
  double mean[kMaxChannels] = {0, 0, 0, 0};
  for (size_t t = 0; t < field.trees().size(); ++t) {
    const CoefficientTree& tree = field.trees()[t];
    if (!(tree.value_mask(0) & 1u)) continue;  // no smooth coefficient: mean 0
    for (int c = 0; c < tree.channels(); ++c) {
      mean[field.tree_first_channel(t) + c] = tree.levels().basis_scale(0) * tree.values()[c];
    }
  }
  field.CodedToInput(mean);
  Flux flux;
  for (int c = 0; c < field.channels(); ++c) flux.per_channel[c] = field.patch().FluxFromMean(mean[c]);
  if (field.channels() == 3) {
    flux.luminous_lm = Luminance(flux.per_channel[0], flux.per_channel[1], flux.per_channel[2]);
  } else if (field.channels() == 1) {
    flux.luminous_lm = flux.per_channel[0];
  } else {
    flux.luminous_lm = std::numeric_limits<double>::quiet_NaN();
  }
  return flux;
}

Image SpatialMean(const CompressedLightField& field) {
  const GridShape& s = field.shape();
  const size_t cells = static_cast<size_t>(s.nk()) * s.nl();
  Image out{s.nk(), s.nl(), field.channels(), std::vector<float>(cells * field.channels(), 0.0f)};
  std::vector<double> coded(cells * field.channels(), 0.0);
  for (size_t t = 0; t < field.trees().size(); ++t) {
    const std::vector<double> part = TreeSpatialMean(field.trees()[t]);
    const int tc = field.trees()[t].channels(), first = field.tree_first_channel(t);
    for (size_t p = 0; p < cells; ++p)
      for (int c = 0; c < tc; ++c) coded[p * field.channels() + first + c] = part[p * tc + c];
  }
  for (size_t p = 0; p < cells; ++p) {
    field.CodedToInput(&coded[p * field.channels()]);
    for (int c = 0; c < field.channels(); ++c) out.data[p * field.channels() + c] = static_cast<float>(coded[p * field.channels() + c]);
  }
  return out;
}

Image FarFieldIntensity(const CompressedLightField& field) {
  Image image = SpatialMean(field);
  const GridShape& s = field.shape();
  const double area = field.patch().area_m2();
  for (int l = 0; l < s.nl(); ++l)
    for (int k = 0; k < s.nk(); ++k) {
      const double cos_theta = CosThetaAt((k + 0.5) / s.nk(), (l + 0.5) / s.nl());
      for (int c = 0; c < image.channels; ++c) {
        float& p = image.data[(static_cast<size_t>(l) * s.nk() + k) * image.channels + c];
        p = static_cast<float>(area * cos_theta * p);
      }
    }
  return image;
}

}  // namespace nfp::codec
