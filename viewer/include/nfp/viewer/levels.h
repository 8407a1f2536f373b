// Levels of detail of a compressed light field (Lalonde & Fournier 1999,
// section 3.7): the tree cut below a level, so that a view can be shown
// coarse first while the camera moves and refined when it stops.
//
// Level n counts as codec::SliceOptions::level does: 0 is the mean alone,
// n keeps the coefficients of tree levels [0, n), levels() is the full tree.
// Dropping every coefficient at tree levels >= n leaves the light field
// box-averaged over the supports of the level-n nodes, exactly (the Haar
// scaling functions of level n span those blocks). Evaluating the cut tree
// walks at most n levels, so a coarse view costs less than a full one.
#pragma once

#include "nfp/codec/codec.h"

namespace nfp::viewer {

// The tree with levels [0, level) kept; level in [0, levels()] (the full
// level returns an equal copy). Throws nfp::Error naming "level"
// when out of range.
codec::CompressedLightField TruncateToLevel(const codec::CompressedLightField& field, int level);
codec::CoefficientTree TruncateTreeToLevel(const codec::CoefficientTree& tree, int level);

}  // namespace nfp::viewer
