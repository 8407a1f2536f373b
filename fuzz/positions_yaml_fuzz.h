// One input of the positions.yaml fuzzer (positions_yaml_fuzzer.cc), shared
// with plan_test, which replays the seeds and fuzz/regressions_positions_yaml/.
#pragma once

#include <string>
#include <string_view>

#include "nfp/acquisition/positions_yaml.h"
#include "nfp/core/error.h"

namespace nfp::fuzz {

// Parses `text`. Returns false if it threw nfp::Error (bad input, the expected
// outcome), true if it parsed; then every angle must be in range, and the
// list written and read back must be the same list (the writer's shortest
// round-trip numbers), or the harness aborts.
inline bool FuzzPositionsYaml(std::string_view text, const std::string& scratch_path) {
  acquisition::PositionList list;
  try {
    list = acquisition::ParsePositionsYaml(std::string(text), "fuzz.yaml");
  } catch (const Error&) {
    return false;
  }
  for (const acquisition::PlannedPosition& p : list.positions) {
    NFP_CHECK(p.angles.latitude_deg >= -90 && p.angles.latitude_deg <= 90);
    NFP_CHECK(p.angles.longitude_deg >= -360 && p.angles.longitude_deg <= 360);
  }
  acquisition::WritePositionsYaml(scratch_path, list);
  const acquisition::PositionList back = acquisition::ReadPositionsYaml(scratch_path);
  NFP_CHECK(back.source == list.source);
  NFP_CHECK_EQ(back.positions.size(), list.positions.size());
  for (size_t i = 0; i < list.positions.size(); ++i) {
    NFP_CHECK(back.positions[i].angles.latitude_deg == list.positions[i].angles.latitude_deg);
    NFP_CHECK(back.positions[i].angles.longitude_deg == list.positions[i].angles.longitude_deg);
    NFP_CHECK(back.positions[i].planned == list.positions[i].planned);
    NFP_CHECK(!list.positions[i].planned || back.positions[i].score == list.positions[i].score);
  }
  return true;
}

}  // namespace nfp::fuzz
