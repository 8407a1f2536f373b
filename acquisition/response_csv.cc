#include "nfp/acquisition/response_csv.h"

#include <charconv>
#include <cmath>

#include "csv_fields.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::acquisition {
namespace {

double Number(const std::string& text, const std::string& file, int line, const std::string& column) {
  double x = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
    throw Error({.file = file, .line = line, .field = column, .value = text, .rule = "must be a number"});
  }
  if (!std::isfinite(x)) {
    throw Error({.file = file, .line = line, .field = column, .value = text, .rule = "must be finite"});
  }
  return x;
}

}  // namespace

ResponseCurve ParseResponseCsv(const std::string& text, const std::string& name) {
  ResponseCurve curve;
  int raw_column = -1, linear_column = -1;
  int line_number = 0, previous_line = 0;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = csv::Trim(text.substr(start, end - start));
    start = end + 1;
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    if (line.find('"') != std::string::npos) {
      throw Error({.file = name, .line = line_number, .rule = "quotes are not supported: a field is a number"});
    }
    const std::vector<std::string> fields = csv::SplitFields(line);
    if (raw_column < 0) {
      const std::string columns = ": a response has two columns, raw_dn and linear_dn (any case)";
      for (size_t i = 0; i < fields.size(); ++i) {
        const std::string column = csv::Lower(fields[i]);
        int* slot = column == "raw_dn" ? &raw_column : column == "linear_dn" ? &linear_column : nullptr;
        if (!slot || *slot >= 0) {
          throw Error({.file = name, .line = line_number, .field = "header", .value = fields[i],
                       .rule = std::string(slot ? "column named twice" : "unknown column") + columns});
        }
        *slot = static_cast<int>(i);
      }
      if (raw_column < 0 || linear_column < 0) {
        throw Error({.file = name, .line = line_number, .field = "header",
                     .rule = std::string("missing column ") + (raw_column < 0 ? "raw_dn" : "linear_dn") + columns});
      }
      continue;
    }
    if (fields.size() != 2) {
      throw Error({.file = name, .line = line_number, .value = std::to_string(fields.size()) + " fields",
                   .rule = "the header has 2 columns"});
    }
    if (curve.raw_dn.size() >= kMaxResponseCsvPoints) {
      throw Error({.file = name, .line = line_number,
                   .rule = "more than " + std::to_string(kMaxResponseCsvPoints) + " points (one per 16-bit code)"});
    }
    const double raw = Number(fields[static_cast<size_t>(raw_column)], name, line_number, "raw_dn");
    const double linear = Number(fields[static_cast<size_t>(linear_column)], name, line_number, "linear_dn");
    if (!curve.raw_dn.empty()) {
      const std::string after = " (line " + std::to_string(previous_line) + ")";
      if (!(raw > curve.raw_dn.back())) {
        throw Error({.file = name, .line = line_number, .field = "raw_dn",
                     .value = fields[static_cast<size_t>(raw_column)],
                     .rule = "must be above the previous point's" + after + ": strictly ascending"});
      }
      if (!(linear > curve.linear_dn.back())) {
        throw Error({.file = name, .line = line_number, .field = "linear_dn",
                     .value = fields[static_cast<size_t>(linear_column)],
                     .rule = "must be above the previous point's" + after + ": a response is monotonic"});
      }
    }
    curve.raw_dn.push_back(raw);
    curve.linear_dn.push_back(linear);
    previous_line = line_number;
  }
  if (raw_column < 0) throw Error({.file = name, .rule = "is empty: a response needs a header row raw_dn,linear_dn"});
  if (curve.raw_dn.size() < 2) {
    throw Error({.file = name,
                 .rule = "has " + std::to_string(curve.raw_dn.size()) + " point(s); a response needs 2 or more"});
  }
  return curve;
}

ResponseCurve ReadResponseCsv(const std::filesystem::path& path) {
  if (csv::Lower(path.extension().string()) != ".csv") {
    throw Error({.file = path.string(), .field = "--response", .rule = "a response curve must be a .csv file"});
  }
  if (!std::filesystem::is_regular_file(path)) {
    throw Error({.file = path.string(), .field = "--response", .rule = "no such file"});
  }
  return ParseResponseCsv(ReadFile(path, kMaxResponseCsvBytes), path.string());
}

}  // namespace nfp::acquisition
