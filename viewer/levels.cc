#include "nfp/viewer/levels.h"

#include <bit>
#include <string>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::viewer {

codec::CoefficientTree TruncateTreeToLevel(const codec::CoefficientTree& tree, int level) {
  const int levels = tree.levels().levels();
  if (level < 0 || level > levels) {
    throw Error({.field = "level", .value = std::to_string(level),
                 .rule = "must be in [0, " + std::to_string(levels) + "]"});
  }
  if (level == 0) {
    // The mean alone: the root's smooth coefficient (selector 0, its first slot).
    std::vector<float> mean;
    if (tree.value_mask(0) & 1u) mean.assign(tree.values().begin(), tree.values().begin() + tree.channels());
    const std::vector<uint16_t> no_children(levels > 1 ? 1 : 0, 0);
    return codec::CoefficientTree::FromMasks(tree.shape(), tree.channels(),
                                             {static_cast<uint16_t>(tree.value_mask(0) & 1u)}, no_children,
                                             std::move(mean), "levels of detail");
  }
  // Nodes are breadth-first, so the nodes above `level` are a prefix, and so
  // are their values.
  std::vector<uint16_t> value_masks, child_masks;
  size_t kept_slots = 0;
  for (size_t node = 0; node < tree.nodes() && tree.node_level(node) < level; ++node) {
    value_masks.push_back(tree.value_mask(node));
    kept_slots += static_cast<size_t>(std::popcount(tree.value_mask(node)));
    const int node_level = tree.node_level(node);
    if (node_level + 1 < levels) child_masks.push_back(node_level + 1 < level ? tree.child_mask(node) : uint16_t{0});
  }
  const std::span<const float> values = tree.values();
  std::vector<float> kept_values(values.begin(), values.begin() + kept_slots * tree.channels());
  return codec::CoefficientTree::FromMasks(tree.shape(), tree.channels(), std::move(value_masks), child_masks,
                                           std::move(kept_values), "levels of detail");
}

codec::CompressedLightField TruncateToLevel(const codec::CompressedLightField& field, int level) {
  std::vector<codec::CoefficientTree> trees;
  for (const codec::CoefficientTree& tree : field.trees()) trees.push_back(TruncateTreeToLevel(tree, level));
  return codec::CompressedLightField::FromParts(field.shape(), field.channels(), field.colour_mode(), field.patch(),
                                                field.units(), std::move(trees), field.quantization(), field.stats(),
                                                "levels of detail");
}

}  // namespace nfp::viewer
