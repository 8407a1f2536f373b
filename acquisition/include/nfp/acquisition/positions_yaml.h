// A list of gantry positions (positions.yaml): what `nfp plan` writes and
// `nfp simulate --positions` (or a real rig's controller) reads, one entry
// per position in the order the gantry visits them.
//
//   format: nfp-positions
//   format_version: 1
//   source: "..."              # optional: what made the list, in words
//   positions:
//     - {latitude_deg: -90, longitude_deg: 0}                 # kept from the first pass
//     - {latitude_deg: -41.8, longitude_deg: 67.5, planned: true, score: 0.012}
//
// Angles as the gantry's encoders state them (acquisition/gantry.h):
// latitude in [-90, 90] degrees, longitude in [-360, 360]. `planned` marks the
// positions a plan added; `score` is the planner's predicted squared error
// share it removes (docs/plan.md). Numbers are written in their shortest
// round-trip form. Parsed strictly (unknown keys, wrong types, out-of-range
// values are errors naming file, line and field).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "nfp/acquisition/gantry.h"

namespace nfp::acquisition {

inline constexpr int kPositionsFormatVersion = 1;
inline constexpr int kMaxListedPositions = 100000;  // as the rig file's count

struct PlannedPosition {
  GantryAngles angles;
  bool planned = false;  // added by a plan (false: kept from the first pass)
  double score = 0;      // the planner's score, 0 for kept positions
};

struct PositionList {
  std::string source;
  std::vector<PlannedPosition> positions;
};

PositionList ReadPositionsYaml(const std::filesystem::path& path);
PositionList ParsePositionsYaml(const std::string& text, const std::string& name);  // for tests and fuzzing
void WritePositionsYaml(const std::filesystem::path& path, const PositionList& list);  // atomic
std::vector<GantryAngles> Angles(const PositionList& list);

}  // namespace nfp::acquisition
