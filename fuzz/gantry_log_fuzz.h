// One input of the gantry log fuzzer (gantry_log_fuzzer.cc), shared with
// acquisition_capture_test's GantryLogFuzz, which replays the seeds and
// fuzz/regressions_gantry_log/.
#pragma once

#include <cmath>
#include <string>
#include <string_view>

#include "nfp/acquisition/gantry_log.h"
#include "nfp/core/error.h"

namespace nfp::fuzz {

// Parses `text` as a CSV gantry log. Returns false if it threw nfp::Error
// (bad input, the expected outcome), true if it parsed; then every row must
// keep the reader's promises (a file name, angles and exposure in range,
// roll 0), or the harness aborts.
inline bool FuzzGantryLog(std::string_view text) {
  acquisition::GantryLog log;
  try {
    log = acquisition::ParseGantryLogCsv(std::string(text), "fuzz.csv");
  } catch (const Error&) {
    return false;
  }
  NFP_CHECK(!log.rows.empty());
  const acquisition::GantryLogRow* gain = nullptr;  // the first row with a gain
  for (const acquisition::GantryLogRow& r : log.rows) {
    if (r.has_gain && !gain) gain = &r;
    NFP_CHECK(!r.file.empty());
    NFP_CHECK(r.line > 0);
    NFP_CHECK(r.elevation_deg >= -90 && r.elevation_deg <= 90);
    NFP_CHECK(r.azimuth_deg >= -360 && r.azimuth_deg <= 720);
    NFP_CHECK(r.exposure_s > 0 && std::isfinite(r.exposure_s));
    NFP_CHECK(r.roll_deg == 0);
    NFP_CHECK(!r.has_gain || r.gain == gain->gain);
  }
  return true;
}

}  // namespace nfp::fuzz
