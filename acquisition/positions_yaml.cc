// positions.yaml (positions_yaml.h).
#include "nfp/acquisition/positions_yaml.h"

#include <limits>
#include <sstream>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

PositionList FromYaml(const io::YamlMap& root) {
  if (root.String("format") != "nfp-positions") root.Fail("format", "must be nfp-positions");
  const int version = root.Integer("format_version", 1, 1000);
  if (version != kPositionsFormatVersion) {
    root.Fail("format_version", "this nfp reads version " + std::to_string(kPositionsFormatVersion));
  }
  PositionList list;
  list.source = root.String("source", "");
  const std::vector<io::YamlMap> items = root.MapList("positions");
  if (items.empty() || items.size() > static_cast<size_t>(kMaxListedPositions)) {
    root.Fail("positions", "must list 1 to " + std::to_string(kMaxListedPositions) + " positions");
  }
  for (const io::YamlMap& p : items) {
    PlannedPosition q;
    q.angles.latitude_deg = p.Number("latitude_deg", -90, 90);
    q.angles.longitude_deg = p.Number("longitude_deg", -360, 360);
    q.planned = p.Bool("planned", false);
    q.score = p.Number("score", 0.0, 0.0, std::numeric_limits<double>::max());
    list.positions.push_back(q);
  }
  root.CheckAllKeysUsed();
  return list;
}

}  // namespace

PositionList ReadPositionsYaml(const std::filesystem::path& path) { return FromYaml(io::YamlMap::LoadFile(path)); }

PositionList ParsePositionsYaml(const std::string& text, const std::string& name) {
  return FromYaml(io::YamlMap::LoadString(text, name));
}

void WritePositionsYaml(const std::filesystem::path& path, const PositionList& list) {
  std::ostringstream s;
  s << "# Gantry positions in visiting order (nfp-positions, docs/plan.md).\n"
    << "format: nfp-positions\nformat_version: " << kPositionsFormatVersion << "\n";
  if (!list.source.empty()) {
    std::string quoted;
    for (char c : list.source) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
    s << "source: \"" << quoted << "\"\n";
  }
  s << "positions:\n";
  for (const PlannedPosition& p : list.positions) {
    s << "  - {latitude_deg: " << io::YamlNumber(p.angles.latitude_deg)
      << ", longitude_deg: " << io::YamlNumber(p.angles.longitude_deg);
    if (p.planned) s << ", planned: true, score: " << io::YamlNumber(p.score);
    s << "}\n";
  }
  WriteFileAtomic(path, s.str());
}

std::vector<GantryAngles> Angles(const PositionList& list) {
  std::vector<GantryAngles> out;
  for (const PlannedPosition& p : list.positions) out.push_back(p.angles);
  return out;
}

}  // namespace nfp::acquisition
