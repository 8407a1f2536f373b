#include "nfp/codec/slice.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "nfp/core/error.h"

namespace nfp::codec {
namespace {

// A 2D slice over the `free` axes at fixed sample indices on the other two,
// for a tree of kChannels channels (a compile-time count keeps the inner
// loops tight).
template <int kChannels>
class Slicer {
 public:
  Slicer(const CoefficientTree& tree, std::array<int, 2> free_axes, std::array<int, 2> fixed_axes,
         std::array<int, 2> fixed_index, const SliceOptions& options)
      : tree_(tree), levels_(tree.levels()), free_(free_axes), fixed_(fixed_axes),
        fixed_index_(fixed_index), filter_(options.filter) {
    NFP_CHECK_EQ(tree.channels(), kChannels);
    const auto log2 = tree.shape().log2();
    j_ = *std::max_element(log2.begin(), log2.end());
    stop_ = options.level < 0 ? j_ : options.level;
    if (stop_ > j_) {
      throw Error({.field = "level", .value = std::to_string(options.level),
                   .rule = "must be in [0, " + std::to_string(j_) + "] for grid " + tree.shape().ToString()});
    }
    for (int i = 0; i < 2; ++i) {
      const int a = free_[i];
      pixel_log2_[i] = std::min(log2[a], j_ - stop_);  // samples per pixel along the axis, log2
      size_[i] = 1 << (log2[a] - pixel_log2_[i]);
    }
    free_bits_ = static_cast<unsigned>((1u << free_[0]) | (1u << free_[1]));
    for (unsigned nu = 0; nu < 16; ++nu)
      free_pattern_[nu] = static_cast<uint8_t>(((nu >> free_[0]) & 1u) | (((nu >> free_[1]) & 1u) << 1));
    for (int level = 0; level < levels_.levels(); ++level) fixed_half_[level] = FixedHalves(level);
  }

  Image Run() {
    Image image{size_[0], size_[1], kChannels,
                std::vector<float>(static_cast<size_t>(size_[0]) * size_[1] * kChannels, 0.0f)};
    image_ = &image;
    Value zero{};
    if (stop_ == 0) {
      Value v{};
      if (filter_ == SliceFilter::kMipmap) {
        v = MeanExcess(0, 0);
      } else if (tree_.value_mask(0) & 1u) {
        for (int c = 0; c < kChannels; ++c) v[c] = levels_.basis_scale(0) * tree_.values()[c];
      }
      Fill({0, 0}, {1 << (pixel_log2_[0]), 1 << (pixel_log2_[1])}, v);
      return image;
    }
    std::vector<Item> current = {{0, {0, 0, 0, 0}, zero}}, next;
    for (int level = 0; level < stop_ && !current.empty(); ++level) {
      next.clear();
      for (const Item& item : current) Visit(item, level, next);
      current.swap(next);
    }
    return image;
  }

 private:
  using Value = std::array<double, kChannels>;
  struct Item {
    uint32_t node;
    std::array<int, 4> m;
    Value value;  // sum of the coarser levels over this node's support
  };

  // Bits of the fixed axes' halves at `level`.
  unsigned FixedHalves(int level) const {
    unsigned h = 0;
    const unsigned active = levels_.active(level);
    for (int a : fixed_) {
      if ((active >> a) & 1u) {
        h |= static_cast<unsigned>((fixed_index_[a == fixed_[0] ? 0 : 1] >> (levels_.shift(level, a) - 1)) & 1)
             << a;
      }
    }
    return h;
  }

  // Adds node's values with selectors in `nu_filter` at the sub-cell `half` into v.
  void AddValues(uint32_t node, int level, unsigned half, unsigned nu_filter_out, Value& v) const {
    const double scale = levels_.basis_scale(level);
    uint32_t slot = tree_.first_value(node);
    for (unsigned bits = tree_.value_mask(node); bits; bits &= bits - 1, ++slot) {
      const unsigned nu = static_cast<unsigned>(std::countr_zero(bits));
      if (nu & nu_filter_out) continue;
      const double s = (std::popcount(nu & half) & 1) ? -scale : scale;
      const float* x = &tree_.values()[static_cast<size_t>(slot) * kChannels];
      for (int c = 0; c < kChannels; ++c) v[c] += s * x[c];
    }
  }

  // Mean over this node's free-axis support of everything at and below it,
  // along the fixed cells: (u, v)-smooth values, and children's means.
  Value MeanExcess(uint32_t node, int level) const {
    Value v{};
    const unsigned half = FixedHalves(level);
    AddValues(node, level, half, free_bits_, v);
    const unsigned cmask = tree_.child_mask(node);
    if (!cmask) return v;
    const unsigned active = levels_.active(level);
    const unsigned fixed_active = active & ~free_bits_;
    const double share = 1.0 / (1u << std::popcount(active & free_bits_));
    uint32_t child = tree_.first_child(node);
    for (unsigned bits = cmask; bits; bits &= bits - 1, ++child) {
      const unsigned b = static_cast<unsigned>(std::countr_zero(bits));
      if ((b & fixed_active) != half) continue;
      const Value e = MeanExcess(child, level + 1);
      for (int c = 0; c < kChannels; ++c) v[c] += share * e[c];
    }
    return v;
  }

  // The node's contribution to each of its (up to) four free-axis sub-cells,
  // indexed by free pattern, in one pass over its values: sum the values of
  // each free pattern signed by the fixed half, then a 2x2 Hadamard
  // butterfly gives every sub-cell (instead of one pass per sub-cell).
  void SubCellValues(uint32_t node, int level, std::array<Value, 4>& out) const {
    // Zeroed channel by channel: a 128-byte `{}` became `rep stos`, slow for short runs.
    std::array<Value, 4> g;
    for (Value& x : g)
      for (int c = 0; c < kChannels; ++c) x[c] = 0.0;
    const unsigned fixed_half = fixed_half_[level];
    uint32_t slot = tree_.first_value(node);
    const float* values = tree_.values().data();
    for (unsigned bits = tree_.value_mask(node); bits; bits &= bits - 1, ++slot) {
      const unsigned nu = static_cast<unsigned>(std::countr_zero(bits));
      Value& acc = g[free_pattern_[nu]];
      const float* x = &values[static_cast<size_t>(slot) * kChannels];
      if (std::popcount(nu & fixed_half) & 1) {
        for (int c = 0; c < kChannels; ++c) acc[c] -= x[c];
      } else {
        for (int c = 0; c < kChannels; ++c) acc[c] += x[c];
      }
    }
    const double scale = levels_.basis_scale(level);
    for (int c = 0; c < kChannels; ++c) {
      const double h0 = g[0][c] + g[1][c], h1 = g[0][c] - g[1][c];
      const double h2 = g[2][c] + g[3][c], h3 = g[2][c] - g[3][c];
      out[0][c] = scale * (h0 + h2);
      out[1][c] = scale * (h1 + h3);
      out[2][c] = scale * (h0 - h2);
      out[3][c] = scale * (h1 - h3);
    }
  }

  void Visit(const Item& item, int level, std::vector<Item>& next) {
    const unsigned active = levels_.active(level);
    const unsigned fixed_half = fixed_half_[level];
    const unsigned free_active = active & free_bits_;
    const unsigned cmask = tree_.child_mask(item.node);
    std::array<Value, 4> sub_value;
    SubCellValues(item.node, level, sub_value);
    for (unsigned sub = free_active;; sub = (sub - 1) & free_active) {
      const unsigned half = sub | fixed_half;
      Value v = item.value;
      const Value& add = sub_value[free_pattern_[sub]];
      for (int c = 0; c < kChannels; ++c) v[c] += add[c];
      // The sub-cell's origin, in samples, along the free axes.
      std::array<int, 2> origin{}, width{};
      for (int i = 0; i < 2; ++i) {
        const int a = free_[i];
        const int shift = levels_.shift(level, a);
        const bool split = (active >> a) & 1u;
        width[i] = 1 << (split ? shift - 1 : shift);
        origin[i] = (item.m[a] << shift) + (((half >> a) & 1u) ? width[i] : 0);
      }
      const bool has_child = (cmask >> half) & 1u;
      const uint32_t child =
          has_child ? tree_.first_child(item.node) + static_cast<uint32_t>(std::popcount(cmask & ((1u << half) - 1u)))
                    : 0;
      if (level + 1 < stop_ && has_child) {
        Item c{child, {}, v};
        for (int a = 0; a < kNumAxes; ++a)
          c.m[a] = ((active >> a) & 1u) ? 2 * item.m[a] + static_cast<int>((half >> a) & 1u) : item.m[a];
        next.push_back(c);
      } else {
        if (level + 1 == stop_ && has_child && filter_ == SliceFilter::kMipmap) {
          const Value e = MeanExcess(child, level + 1);
          for (int c = 0; c < kChannels; ++c) v[c] += e[c];
        }
        Fill(origin, width, v);
      }
      if (sub == 0) break;
    }
  }

  // Sets the pixels covering samples [origin, origin + width) on the free axes.
  void Fill(std::array<int, 2> origin, std::array<int, 2> width, const Value& v) {
    const int x0 = origin[0] >> pixel_log2_[0], x1 = (origin[0] + width[0]) >> pixel_log2_[0];
    const int y0 = origin[1] >> pixel_log2_[1], y1 = (origin[1] + width[1]) >> pixel_log2_[1];
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        float* p = &image_->data[(static_cast<size_t>(y) * size_[0] + x) * kChannels];
        for (int c = 0; c < kChannels; ++c) p[c] = static_cast<float>(v[c]);
      }
  }

  const CoefficientTree& tree_;
  const HaarLevels& levels_;
  std::array<int, 2> free_, fixed_, fixed_index_;
  SliceFilter filter_;
  int j_ = 0, stop_ = 0;
  std::array<int, 2> pixel_log2_{}, size_{};
  unsigned free_bits_ = 0;
  std::array<uint8_t, 16> free_pattern_{};  // nu -> its bits on free_[0], free_[1] as bits 0, 1
  std::array<unsigned, kMaxAxisLog2 + 1> fixed_half_{};  // FixedHalves per level
  Image* image_ = nullptr;
};

Image RunSlicer(const CoefficientTree& tree, std::array<int, 2> free_axes, std::array<int, 2> fixed_axes,
                std::array<int, 2> fixed_index, const SliceOptions& options) {
  switch (tree.channels()) {
    case 1: return Slicer<1>(tree, free_axes, fixed_axes, fixed_index, options).Run();
    case 2: return Slicer<2>(tree, free_axes, fixed_axes, fixed_index, options).Run();
    case 3: return Slicer<3>(tree, free_axes, fixed_axes, fixed_index, options).Run();
    default: return Slicer<4>(tree, free_axes, fixed_axes, fixed_index, options).Run();
  }
}

int CellIndex(double x, int n, const char* field) {
  if (!(x >= 0.0 && x <= 1.0)) {
    throw Error({.field = field, .value = std::to_string(x), .rule = "must be in [0, 1]"});
  }
  return std::min(n - 1, static_cast<int>(x * n));
}

Image Combine(const CompressedLightField& field, const std::vector<Image>& parts) {
  Image out{parts[0].width, parts[0].height, field.channels(),
            std::vector<float>(static_cast<size_t>(parts[0].width) * parts[0].height * field.channels())};
  const size_t pixels = static_cast<size_t>(out.width) * out.height;
  for (size_t t = 0; t < parts.size(); ++t) {
    const int first = field.tree_first_channel(t);
    for (size_t p = 0; p < pixels; ++p)
      for (int c = 0; c < parts[t].channels; ++c)
        out.data[p * out.channels + first + c] = parts[t].data[p * parts[t].channels + c];
  }
  for (size_t p = 0; p < pixels; ++p) field.CodedToInput(&out.data[p * out.channels]);
  return out;
}

}  // namespace

Image DirectionalSlice(const CoefficientTree& tree, double kappa, double lambda,
                       const SliceOptions& options) {
  const GridShape& s = tree.shape();
  return RunSlicer(tree, {kAxisU, kAxisV}, {kAxisKappa, kAxisLambda},
                   {CellIndex(kappa, s.nk(), "kappa"), CellIndex(lambda, s.nl(), "lambda")}, options);
}

Image PositionalSlice(const CoefficientTree& tree, double u, double v, const SliceOptions& options) {
  const GridShape& s = tree.shape();
  return RunSlicer(tree, {kAxisKappa, kAxisLambda}, {kAxisU, kAxisV},
                   {CellIndex(u, s.nu(), "u"), CellIndex(v, s.nv(), "v")}, options);
}

Image DirectionalSlice(const CompressedLightField& field, double kappa, double lambda,
                       const SliceOptions& options) {
  std::vector<Image> parts;
  for (const CoefficientTree& tree : field.trees()) parts.push_back(DirectionalSlice(tree, kappa, lambda, options));
  return Combine(field, parts);
}

Image PositionalSlice(const CompressedLightField& field, double u, double v,
                      const SliceOptions& options) {
  std::vector<Image> parts;
  for (const CoefficientTree& tree : field.trees()) parts.push_back(PositionalSlice(tree, u, v, options));
  return Combine(field, parts);
}

}  // namespace nfp::codec
