// A camera's response curve as a lab tabulates it, for `nfp import
// --response` (docs/capture-format.md, "Importing"): the inverse response,
// the linear DN each raw DN stands for, as capture.yaml's
// photometric.response holds it.
//
// CSV: a header row naming the two columns raw_dn and linear_dn (any case,
// either order, nothing else), then one point per row; comma separated,
// surrounding spaces trimmed, no quoting, blank lines and lines starting
// with '#' skipped. 2 to 65536 points (one per 16-bit code), finite, both
// columns strictly ascending (a response is monotonic). Every error is an
// nfp::Error naming the file, line and column.
#pragma once

#include <filesystem>
#include <string>

#include "nfp/acquisition/capture_manifest.h"

namespace nfp::acquisition {

inline constexpr size_t kMaxResponseCsvPoints = 65536;
inline constexpr uint64_t kMaxResponseCsvBytes = 8 << 20;  // 65536 rows of two 17-digit numbers, with room

// Parses CSV text as if read from file `name`. Throws nfp::Error.
ResponseCurve ParseResponseCsv(const std::string& text, const std::string& name);
// Reads a .csv file. Throws nfp::Error.
ResponseCurve ReadResponseCsv(const std::filesystem::path& path);

}  // namespace nfp::acquisition
