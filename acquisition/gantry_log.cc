#include "nfp/acquisition/gantry_log.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>

#include "csv_fields.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

constexpr double kMaxExposure_s = 3600;  // as capture.yaml's frames
const std::vector<std::string> kRequired{"file", "kind", "azimuth_deg", "elevation_deg", "exposure_s"};
const std::vector<std::string> kOptional{"position", "roll_deg", "gain"};

using csv::Lower;
using csv::SplitFields;
using csv::Trim;

// One row's values by column name (lower case), with where they came from.
struct Fields {
  std::string file;
  int line = 0;
  std::map<std::string, std::string> values;

  [[noreturn]] void Fail(const std::string& column, const std::string& rule) const {
    const auto it = values.find(column);
    throw Error({.file = file, .line = line, .field = column, .value = it == values.end() ? "" : it->second,
                 .rule = rule});
  }
  std::optional<std::string> Get(const std::string& column) const {
    const auto it = values.find(column);
    if (it == values.end() || it->second.empty()) return std::nullopt;
    return it->second;
  }
  std::string Required(const std::string& column) const {
    const std::optional<std::string> v = Get(column);
    if (!v) Fail(column, "is empty; every row needs it");
    return *v;
  }
  double Number(const std::string& column, double lo, double hi) const {
    const std::string text = Required(column);
    double x = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
    if (ec != std::errc() || end != text.data() + text.size()) Fail(column, "must be a number");
    if (!std::isfinite(x)) Fail(column, "must be finite");
    if (x < lo || x > hi) Fail(column, "must be in [" + io::YamlNumber(lo) + ", " + io::YamlNumber(hi) + "]");
    return x;
  }
};

GantryLogRow ParseRow(const Fields& f) {
  GantryLogRow row;
  row.line = f.line;
  row.file = f.Required("file");
  const std::string kind = Lower(f.Required("kind"));
  if (kind == "target") row.kind = LogFrameKind::kTarget;
  else if (kind == "luminance") row.kind = LogFrameKind::kLuminance;
  else if (kind == "dark") row.kind = LogFrameKind::kDark;
  else f.Fail("kind", "must be target (the board, lamp off), luminance (lamp on) or dark (lens capped)");
  row.azimuth_deg = f.Number("azimuth_deg", -360, 720);
  row.elevation_deg = f.Number("elevation_deg", -90, 90);
  row.exposure_s = f.Number("exposure_s", 0, kMaxExposure_s);
  if (!(row.exposure_s > 0)) f.Fail("exposure_s", "must be positive");
  if (f.Get("position")) {
    const double p = f.Number("position", 0, kMaxGantryLogRows);
    if (p != std::floor(p)) f.Fail("position", "must be a whole number");
    row.position = static_cast<int>(p);
  }
  if (f.Get("roll_deg")) {
    row.roll_deg = f.Number("roll_deg", -360, 360);
    if (row.roll_deg != 0) {
      f.Fail("roll_deg", "must be 0: capture format 1 has no roll (the gantry fixes it; a camera mounted turned "
                         "is a mount rotation that calibration estimates)");
    }
  }
  if (f.Get("gain")) {
    row.has_gain = true;
    row.gain = f.Number("gain", -1e6, 1e6);
  }
  return row;
}

void CheckColumns(const std::vector<std::string>& names, const std::string& file, int line) {
  std::string missing, unknown;
  for (const std::string& r : kRequired) {
    if (std::find(names.begin(), names.end(), r) == names.end()) missing += (missing.empty() ? "" : ", ") + r;
  }
  for (const std::string& n : names) {
    if (std::find(kRequired.begin(), kRequired.end(), n) == kRequired.end() &&
        std::find(kOptional.begin(), kOptional.end(), n) == kOptional.end()) {
      unknown += (unknown.empty() ? "" : ", ") + (n.empty() ? std::string("(empty)") : n);
    }
  }
  for (size_t i = 0; i < names.size(); ++i) {
    if (std::find(names.begin() + static_cast<std::ptrdiff_t>(i) + 1, names.end(), names[i]) != names.end()) {
      throw Error({.file = file, .line = line, .field = names[i], .rule = "column named twice"});
    }
  }
  if (!missing.empty() || !unknown.empty()) {
    std::string rule;
    if (!missing.empty()) rule = "missing column(s): " + missing;
    if (!unknown.empty()) rule += (rule.empty() ? "" : "; ") + std::string("unknown column(s): ") + unknown;
    rule += " (columns, any case: file, kind, azimuth_deg, elevation_deg, exposure_s; optional position, roll_deg, gain)";
    throw Error({.file = file, .line = line, .field = "header", .rule = rule});
  }
}

// Every row with a gain must have the first one's.
void CheckGain(const GantryLog& log) {
  const GantryLogRow* first = nullptr;
  for (const GantryLogRow& r : log.rows) {
    if (!r.has_gain) continue;
    if (!first) first = &r;
    if (r.gain != first->gain) {
      throw Error({.file = log.file, .line = r.line, .field = "gain", .value = io::YamlNumber(r.gain),
                   .rule = "differs from line " + std::to_string(first->line) + "'s " + io::YamlNumber(first->gain) +
                           ": a capture has one gain (capture.yaml sensor.gain_e_per_dn)"});
    }
  }
}

}  // namespace

GantryLog ParseGantryLogCsv(const std::string& text, const std::string& name) {
  GantryLog log;
  log.file = name;
  std::vector<std::string> columns;
  int line_number = 0;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = Trim(text.substr(start, end - start));
    start = end + 1;
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    if (line.find('"') != std::string::npos) {
      throw Error({.file = name, .line = line_number, .rule = "quotes are not supported: a field cannot hold a comma"});
    }
    std::vector<std::string> fields = SplitFields(line);
    if (columns.empty()) {
      for (std::string& f : fields) columns.push_back(Lower(f));
      CheckColumns(columns, name, line_number);
      continue;
    }
    if (fields.size() != columns.size()) {
      throw Error({.file = name, .line = line_number, .value = std::to_string(fields.size()) + " fields",
                   .rule = "the header has " + std::to_string(columns.size()) + " columns"});
    }
    if (log.rows.size() >= static_cast<size_t>(kMaxGantryLogRows)) {
      throw Error({.file = name, .line = line_number, .rule = "more than 1000000 rows"});
    }
    Fields f{.file = name, .line = line_number, .values = {}};
    for (size_t i = 0; i < columns.size(); ++i) f.values[columns[i]] = fields[i];
    log.rows.push_back(ParseRow(f));
  }
  if (columns.empty()) throw Error({.file = name, .rule = "is empty: a log needs a header row and one row per image"});
  if (log.rows.empty()) throw Error({.file = name, .rule = "has a header but no rows"});
  CheckGain(log);
  return log;
}

GantryLog ReadGantryLog(const fs::path& path) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".csv") return ParseGantryLogCsv(ReadFile(path, kMaxGantryLogBytes), path.string());
  if (ext != ".yaml" && ext != ".yml") {
    throw Error({.file = path.string(), .rule = "a gantry log must be .csv, .yaml or .yml"});
  }
  const io::YamlMap top = io::YamlMap::LoadFile(path);
  GantryLog log;
  log.file = path.string();
  const std::vector<io::YamlMap> frames = top.MapList("frames");
  if (frames.empty()) top.Fail("frames", "needs one entry per image");
  if (frames.size() > static_cast<size_t>(kMaxGantryLogRows)) top.Fail("frames", "more than 1000000 entries");
  const YAML::Node root = YAML::LoadFile(path.string());
  for (size_t i = 0; i < frames.size(); ++i) {
    const YAML::Node node = root["frames"][i];
    Fields f{.file = path.string(), .line = node.Mark().line + 1, .values = {}};
    std::vector<std::string> names;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar() || !it->second.IsScalar()) {
        frames[i].Fail("", "every value must be a plain scalar");
      }
      names.push_back(Lower(it->first.Scalar()));
      f.values[names.back()] = it->second.Scalar();
    }
    CheckColumns(names, path.string(), f.line);
    log.rows.push_back(ParseRow(f));
  }
  top.CheckOwnKeysUsed();
  CheckGain(log);
  return log;
}

}  // namespace nfp::acquisition
