#include "nfp/codec/blockwise.h"

#include <algorithm>
#include <queue>
#include <string>

#include "encode_internal.h"
#include "nfp/core/error.h"

namespace nfp::codec {
namespace {

using encoding::Candidate;

// Where a tile's in-place coefficients sit in the whole grid's layout. A
// tile-local coefficient at level L_t (the finest level any axis places it
// at) is the whole grid's coefficient at level L_t + J - j; along axis a
// with c = the tile's node count at L_t and C tiles, offset m and selector
// bit nu_a become m + tile * c and nu_a * C * c.
class TileMap {
 public:
  explicit TileMap(const SpatialBlocks& blocks) : shape_(blocks.shape()), coarse_(blocks.coarse()) {
    const std::array<int, 4>& tile = blocks.tile();
    const HaarLevels levels(GridShape{tile});
    for (int a = 0; a < kNumAxes; ++a) {
      axis_level_[a].assign(static_cast<size_t>(tile[a]), 0);
      for (int l = 0; l < levels.levels(); ++l) {
        count_[a][l] = levels.count(l, a);
        if (!((levels.active(l) >> a) & 1u)) continue;
        for (int p = levels.count(l, a); p < 2 * levels.count(l, a); ++p) axis_level_[a][p] = static_cast<uint8_t>(l);
      }
    }
  }

  int64_t Global(const std::array<int, 4>& tile, const std::array<int, 4>& p) const {
    int level = 0;
    for (int a = 0; a < kNumAxes; ++a) level = std::max<int>(level, axis_level_[a][p[a]]);
    std::array<int, 4> g{};
    for (int a = 0; a < kNumAxes; ++a) {
      const int c = count_[a][level];
      g[a] = tile[a] * c + (p[a] >= c ? p[a] - c + coarse_.size[a] * c : p[a]);
    }
    return shape_.Index(g[0], g[1], g[2], g[3]);
  }

 private:
  GridShape shape_;
  GridShape coarse_;
  std::array<std::vector<uint8_t>, 4> axis_level_;
  std::array<std::array<int, kMaxAxisLog2 + 1>, 4> count_{};
};

std::array<int, 4> Unravel(const GridShape& shape, int64_t i) {
  std::array<int, 4> p{};
  for (int a = 0; a < kNumAxes; ++a) {
    p[a] = static_cast<int>(i % shape.size[a]);
    i /= shape.size[a];
  }
  return p;
}

// Merges ranked runs into one ranked list (RanksBefore is a total order, so
// this is the ranking of all of them together).
std::vector<Candidate> MergeRanked(const std::vector<const std::vector<Candidate>*>& runs) {
  size_t total = 0;
  for (const auto* run : runs) total += run->size();
  std::vector<Candidate> merged;
  merged.reserve(total);
  using Head = std::pair<size_t, size_t>;  // run, position
  auto after = [&](const Head& a, const Head& b) {
    return encoding::RanksBefore((*runs[b.first])[b.second], (*runs[a.first])[a.second]);
  };
  std::priority_queue<Head, std::vector<Head>, decltype(after)> heads(after);
  for (size_t r = 0; r < runs.size(); ++r)
    if (!runs[r]->empty()) heads.push({r, 0});
  while (!heads.empty()) {
    const Head h = heads.top();
    heads.pop();
    merged.push_back((*runs[h.first])[h.second]);
    if (h.second + 1 < runs[h.first]->size()) heads.push({h.first, h.second + 1});
  }
  return merged;
}

}  // namespace

SpatialBlocks::SpatialBlocks(const GridShape& shape, int side_log2) : shape_(shape), side_log2_(side_log2) {
  ValidateGridShape(shape);
  const std::array<int, 4> log2 = shape.log2();
  const int j_max = *std::max_element(log2.begin(), log2.end());
  if (side_log2 < 0 || side_log2 > j_max) {
    throw Error({.field = "block_side_log2", .value = std::to_string(side_log2),
                 .rule = "must be in [0, " + std::to_string(j_max) + "] for the grid " + shape.ToString()});
  }
  for (int a = 0; a < kNumAxes; ++a) {
    tile_[a] = std::min(shape.size[a], 1 << side_log2);
    coarse_.size[a] = shape.size[a] / tile_[a];
  }
}

std::array<int, 2> SpatialBlocks::origin(int64_t block) const {
  NFP_CHECK(block >= 0 && block < count());
  return {static_cast<int>(block % coarse_.nu()) * tile_[0], static_cast<int>(block / coarse_.nu()) * tile_[1]};
}

GridShape SpatialBlocks::block_shape() const { return GridShape{{tile_[0], tile_[1], shape_.nk(), shape_.nl()}}; }

BlockCoefficients::BlockCoefficients() = default;
BlockCoefficients::~BlockCoefficients() = default;
BlockCoefficients::BlockCoefficients(BlockCoefficients&&) noexcept = default;
BlockCoefficients& BlockCoefficients::operator=(BlockCoefficients&&) noexcept = default;
size_t BlockCoefficients::bytes() const { return tiles.size() * sizeof(float) + ranked.size() * sizeof(Candidate); }

LightField ExtractBlock(const LightField& field, const SpatialBlocks& blocks, int64_t block) {
  NFP_CHECK(field.shape() == blocks.shape());
  const GridShape bs = blocks.block_shape();
  const auto [u0, v0] = blocks.origin(block);
  LightField out(bs, field.channels());
  for (int c = 0; c < field.channels(); ++c)
    for (int l = 0; l < bs.nl(); ++l)
      for (int k = 0; k < bs.nk(); ++k)
        for (int v = 0; v < bs.nv(); ++v) {
          const float* row = &field.channel(c)[field.shape().Index(u0, v0 + v, k, l)];
          std::copy(row, row + bs.nu(), &out.channel(c)[bs.Index(0, v, k, l)]);
        }
  return out;
}

BlockCoefficients TransformBlock(const SpatialBlocks& blocks, int64_t block, const LightField& block_field,
                                 const EncodeOptions& options) {
  options.Validate();
  if (block < 0 || block >= blocks.count()) {
    throw Error({.field = "block", .value = std::to_string(block),
                 .rule = "must be in [0, " + std::to_string(blocks.count()) + ")"});
  }
  const GridShape bs = blocks.block_shape();
  if (block_field.shape() != bs) {
    throw Error({.field = "block", .value = block_field.shape().ToString(), .rule = "must be " + bs.ToString()});
  }
  block_field.CheckFinite("input light field");
  const int channels = block_field.channels();
  const ColourMode mode = encoding::EffectiveColourMode(options.colour, channels);
  const bool joint = IsJoint(mode);
  const GridShape tile{blocks.tile()};
  const int64_t ts = tile.samples(), block_samples = bs.samples();
  const int ck = blocks.coarse().nk(), cl = blocks.coarse().nl();
  const TileMap map(blocks);
  const std::array<int, 2> at{static_cast<int>(block % blocks.coarse().nu()),
                              static_cast<int>(block / blocks.coarse().nu())};

  BlockCoefficients out;
  out.block = block;
  out.channels = channels;
  out.energy = encoding::SpatialTreeSum(encoding::CellEnergies(block_field), bs.nu(), bs.nv());
  out.tiles.resize(static_cast<size_t>(channels * block_samples));
  std::vector<float> buffer(static_cast<size_t>(channels * ts));
  for (int tl = 0; tl < cl; ++tl)
    for (int tk = 0; tk < ck; ++tk) {
      for (int c = 0; c < channels; ++c)
        for (int l = 0; l < tile.nl(); ++l)
          for (int k = 0; k < tile.nk(); ++k)
            for (int v = 0; v < tile.nv(); ++v) {
              const float* row = &block_field.channel(c)[bs.Index(0, v, tk * tile.nk() + k, tl * tile.nl() + l)];
              std::copy(row, row + tile.nu(), &buffer[c * ts + tile.Index(0, v, k, l)]);
            }
      encoding::CodedHaar(tile, channels, mode, buffer);
      const int64_t first = (int64_t{tl} * ck + tk) * ts;
      for (int c = 0; c < channels; ++c)
        std::copy(buffer.begin() + c * ts, buffer.begin() + (c + 1) * ts, out.tiles.begin() + c * block_samples + first);
      // The tile's smooth coefficient (position 0) goes on to the coarse grid.
      for (int64_t i = 1; i < ts; ++i) {
        const int64_t global = map.Global({at[0], at[1], tk, tl}, Unravel(tile, i));
        encoding::AddCandidates(buffer, ts, i, global, channels, joint, options.channel_weights, out.ranked, out.nonzero);
      }
    }
  std::sort(out.ranked.begin(), out.ranked.end(), [](const Candidate& a, const Candidate& b) { return encoding::RanksBefore(a, b); });
  return out;
}

CompressedLightField AssembleBlocks(const SpatialBlocks& blocks, std::vector<BlockCoefficients> parts,
                                    const EncodeOptions& options) {
  options.Validate();
  const GridShape& shape = blocks.shape();
  const GridShape& coarse = blocks.coarse();
  const GridShape tile{blocks.tile()};
  const int64_t samples = shape.samples(), ts = tile.samples(), block_samples = blocks.block_shape().samples();
  const int64_t coarse_samples = coarse.samples();
  if (static_cast<int64_t>(parts.size()) != blocks.count()) {
    throw Error({.field = "blocks", .value = std::to_string(parts.size()),
                 .rule = "the grid has " + std::to_string(blocks.count()) + " blocks"});
  }
  const int channels = parts.empty() ? 0 : parts[0].channels;
  std::vector<uint8_t> seen(static_cast<size_t>(blocks.count()), 0);
  for (const BlockCoefficients& p : parts) {
    const std::string name = "block " + std::to_string(p.block);
    if (p.block < 0 || p.block >= blocks.count()) throw Error({.field = name, .rule = "no such block"});
    if (seen[p.block]++) throw Error({.field = name, .rule = "given twice"});
    if (p.channels != channels || static_cast<int64_t>(p.tiles.size()) != channels * block_samples) {
      throw Error({.field = name, .rule = "its channels or coefficient count differ from the other blocks'"});
    }
  }

  encoding::RankedCoefficients ranked;
  ranked.shape = shape;
  ranked.channels = channels;
  ranked.colour = encoding::EffectiveColourMode(options.colour, channels);
  ranked.planes.assign(static_cast<size_t>(channels * samples), 0.0f);
  std::vector<float> smooth(static_cast<size_t>(channels * coarse_samples), 0.0f);
  std::vector<double> energy(static_cast<size_t>(blocks.count()), 0.0);
  const TileMap map(blocks);
  for (const BlockCoefficients& p : parts) {
    const std::array<int, 2> at{static_cast<int>(p.block % coarse.nu()), static_cast<int>(p.block / coarse.nu())};
    for (int tl = 0; tl < coarse.nl(); ++tl)
      for (int tk = 0; tk < coarse.nk(); ++tk) {
        const int64_t first = (int64_t{tl} * coarse.nk() + tk) * ts;
        for (int c = 0; c < channels; ++c) {
          const float* in = &p.tiles[c * block_samples + first];
          smooth[c * coarse_samples + coarse.Index(at[0], at[1], tk, tl)] = in[0];
          for (int64_t i = 1; i < ts; ++i) ranked.planes[c * samples + map.Global({at[0], at[1], tk, tl}, Unravel(tile, i))] = in[i];
        }
      }
    energy[p.block] = p.energy;
    ranked.nonzero += p.nonzero;
  }
  // The coarsest J - j levels, already in coded colours.
  encoding::CodedHaar(coarse, channels, ColourMode::kSeparate, smooth);
  std::vector<Candidate> coarse_ranked;
  for (int64_t i = 0; i < coarse_samples; ++i) {
    const std::array<int, 4> q = Unravel(coarse, i);
    const int64_t global = shape.Index(q[0], q[1], q[2], q[3]);
    for (int c = 0; c < channels; ++c) ranked.planes[c * samples + global] = smooth[c * coarse_samples + i];
    encoding::AddCandidates(smooth, coarse_samples, i, global, channels, IsJoint(ranked.colour),
                            options.channel_weights, coarse_ranked, ranked.nonzero);
  }
  std::sort(coarse_ranked.begin(), coarse_ranked.end(), [](const Candidate& a, const Candidate& b) { return encoding::RanksBefore(a, b); });
  std::vector<const std::vector<Candidate>*> runs = {&coarse_ranked};
  for (const BlockCoefficients& p : parts) runs.push_back(&p.ranked);
  ranked.ranked = MergeRanked(runs);
  parts.clear();
  ranked.data_energy = encoding::SpatialTreeSum(std::move(energy), coarse.nu(), coarse.nv());
  return CompressedLightField::FromRanked(std::move(ranked), options);
}

CompressedLightField EncodeInBlocks(const LightField& field, int side_log2, const EncodeOptions& options) {
  const SpatialBlocks blocks(field.shape(), side_log2);
  std::vector<BlockCoefficients> parts;
  for (int64_t b = 0; b < blocks.count(); ++b)
    parts.push_back(TransformBlock(blocks, b, ExtractBlock(field, blocks, b), options));
  return AssembleBlocks(blocks, std::move(parts), options);
}

}  // namespace nfp::codec
