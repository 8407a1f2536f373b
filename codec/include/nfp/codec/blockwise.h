// Encoding a light field in spatial blocks (docs/scaling.md, "128^4: a
// plan", step 3).
//
// A block is a square of 2^j x 2^j spatial cells (fewer along an axis with
// fewer cells) at multiples of 2^j, with every direction cell. Along every
// axis the finest j levels of the Haar transform combine only cells within
// min(N, 2^j) of each other, so a block is cut into tiles of min(N, 2^j)
// cells per axis and each tile is transformed alone: its details are,
// bit for bit, the whole grid's coefficients of the finest j levels there,
// and its one smooth coefficient is the whole grid's level-(J - j) smooth
// value. The assembly puts those smooth values into a coarse grid of
// N / min(N, 2^j) per axis and transforms it: the whole grid's coarsest
// J - j levels.
//
// Selection: the whole-grid encode ranks every non-zero coefficient by a
// total order (weighted magnitude, then whole-grid position, then channel)
// and keeps a prefix of that ranking chosen by the budget. Each block ranks
// its own candidates by the same order; the assembly merges the blocks' and
// the coarse grid's ranked lists (a k-way merge of sorted runs gives the one
// order) and hands them to the same selection (CompressedLightField::
// FromRanked). The data energy is summed along a spatial tree of which every
// block is a node (encode_internal.h), in Encode too. So the assembled field
// is the whole-grid encode, byte for byte in its .wlf, for every budget,
// quantization and colour mode.
//
// What the assembly still holds whole: the ranked candidates and the dense
// coefficient planes the tree and the quantization are built from. Building
// the tree from per-block subtrees is step 4 of the plan.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "nfp/codec/codec.h"

namespace nfp::codec {

namespace encoding {
struct Candidate;
}

// The blocks of a grid for a block side of 2^side_log2 spatial cells.
class SpatialBlocks {
 public:
  // Throws nfp::Error (field "block_side_log2") unless 0 <= side_log2 <= J,
  // J the grid's number of Haar levels (the largest log2 of its sizes).
  SpatialBlocks(const GridShape& shape, int side_log2);

  const GridShape& shape() const { return shape_; }
  int side_log2() const { return side_log2_; }
  // Cells per axis of one tile, min(N, 2^j); the block is tile u x tile v x Nk x Nl.
  const std::array<int, 4>& tile() const { return tile_; }
  // Tiles per axis of the whole grid: the coarse grid's shape.
  const GridShape& coarse() const { return coarse_; }
  int64_t count() const { return int64_t{coarse_.nu()} * coarse_.nv(); }
  // Block b covers u in [origin_u, origin_u + tile u), likewise v; b = bv * (Nu / tile u) + bu.
  std::array<int, 2> origin(int64_t block) const;
  GridShape block_shape() const;

 private:
  GridShape shape_;
  int side_log2_ = 0;
  std::array<int, 4> tile_{};
  GridShape coarse_;
};

// What one block hands the assembly.
struct BlockCoefficients {
  int64_t block = 0;
  int channels = 0;
  // channels x block samples: each tile's in-place Haar coefficients, tile
  // after tile (direction tiles in lambda, kappa order), in coded colours.
  std::vector<float> tiles;
  // The block's non-zero candidates, whole-grid positions, ranked.
  std::vector<encoding::Candidate> ranked;
  int64_t nonzero = 0;
  double energy = 0.0;  // the block's data energy, its node of the spatial tree
  size_t bytes() const;  // what it holds: coefficients and candidates
  BlockCoefficients();
  ~BlockCoefficients();
  BlockCoefficients(BlockCoefficients&&) noexcept;
  BlockCoefficients& operator=(BlockCoefficients&&) noexcept;
};

// The cells of block `block` of `field` (block_shape(), every channel).
LightField ExtractBlock(const LightField& field, const SpatialBlocks& blocks, int64_t block);

// Transforms and ranks one block (`block_field` has blocks.block_shape()).
// Throws nfp::Error for non-finite samples, invalid options or an overflow.
BlockCoefficients TransformBlock(const SpatialBlocks& blocks, int64_t block, const LightField& block_field,
                                 const EncodeOptions& options);

// The encoding of the whole grid from every block, in any order (each
// exactly once): byte-identical to CompressedLightField::Encode of the field
// with the same options. Throws nfp::Error if a block is missing, repeated
// or of another shape.
CompressedLightField AssembleBlocks(const SpatialBlocks& blocks, std::vector<BlockCoefficients> parts,
                                    const EncodeOptions& options);

// Every block in turn, then the assembly: what a sharded run does, in one process.
CompressedLightField EncodeInBlocks(const LightField& field, int side_log2, const EncodeOptions& options);

}  // namespace nfp::codec
