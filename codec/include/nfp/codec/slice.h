// Slice reconstruction (Lalonde & Fournier 1999, 3.7 and Figure 5).
//
// A breadth-first traversal of the tree produces a whole 2D slice at once:
// a fixed direction (kappa, lambda) gives the Nu x Nv image of the patch seen
// from that direction; a fixed point (u, v) gives the Nk x Nl angular image.
// The work is O(pixels produced) rather than O(pixels log n) for
// pixel-by-pixel evaluation. Stopping at a level gives a smaller image:
//   kMipmap   - each pixel is the exact box-filtered (mip-map) average of the
//               full-resolution slice over its block;
//   kTruncate - the finer levels are dropped (the paper's LOD), which is the
//               slice of the 4D box-filtered field: cheaper, and equal to
//               kMipmap where L is constant across the fixed axes' cells.
#pragma once

#include <vector>

#include "nfp/codec/codec.h"
#include "nfp/codec/internal/tree.h"

namespace nfp::codec {

// A float image, row-major, channels interleaved: data[(y * width + x) * channels + c].
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;
  float at(int x, int y, int c = 0) const { return data[(size_t(y) * width + x) * channels + c]; }
};

enum class SliceFilter { kMipmap, kTruncate };

struct SliceOptions {
  // Levels of detail to keep, counted from the coarsest: 0 gives one pixel
  // (the mean), levels() (or -1) the full resolution. At level n an axis of
  // size N gives min(N, 2^(n - J + log2 N)) pixels, J = levels().
  int level = -1;
  SliceFilter filter = SliceFilter::kMipmap;
};

// Fixed direction: the cell containing (kappa, lambda) in [0, 1]^2; x = u, y = v.
// Throws nfp::Error if kappa or lambda lies outside [0, 1] or the level is out of range.
Image DirectionalSlice(const CoefficientTree& tree, double kappa, double lambda,
                       const SliceOptions& options = {});
// Fixed point: the cell containing (u, v); x = kappa, y = lambda.
Image PositionalSlice(const CoefficientTree& tree, double u, double v,
                      const SliceOptions& options = {});

// The same over every tree of a compressed light field, in its input colours.
Image DirectionalSlice(const CompressedLightField& field, double kappa, double lambda,
                       const SliceOptions& options = {});
Image PositionalSlice(const CompressedLightField& field, double u, double v,
                      const SliceOptions& options = {});

}  // namespace nfp::codec
