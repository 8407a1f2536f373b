// One input of the response-curve fuzzer (response_csv_fuzzer.cc), shared
// with acquisition_capture_test's ResponseCsvFuzz, which replays the seeds
// and fuzz/regressions_response_csv/.
#pragma once

#include <cmath>
#include <string>
#include <string_view>

#include "nfp/acquisition/response_csv.h"
#include "nfp/core/error.h"

namespace nfp::fuzz {

// Parses `text` as a response-curve CSV. Returns false if it threw
// nfp::Error (bad input, the expected outcome), true if it parsed; then the
// curve must keep the reader's promises (2 to 65536 finite points, both
// columns strictly ascending), or the harness aborts.
inline bool FuzzResponseCsv(std::string_view text) {
  acquisition::ResponseCurve curve;
  try {
    curve = acquisition::ParseResponseCsv(std::string(text), "fuzz.csv");
  } catch (const Error&) {
    return false;
  }
  NFP_CHECK(curve.raw_dn.size() == curve.linear_dn.size());
  NFP_CHECK(curve.raw_dn.size() >= 2 && curve.raw_dn.size() <= acquisition::kMaxResponseCsvPoints);
  for (size_t i = 0; i < curve.raw_dn.size(); ++i) {
    NFP_CHECK(std::isfinite(curve.raw_dn[i]) && std::isfinite(curve.linear_dn[i]));
    NFP_CHECK(i == 0 || (curve.raw_dn[i] > curve.raw_dn[i - 1] && curve.linear_dn[i] > curve.linear_dn[i - 1]));
  }
  return true;
}

}  // namespace nfp::fuzz
