// IES LM-63-2019 and LM-63-2002 files, photometric type C.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "nfp/core/error.h"
#include "nfp/photometry/luminaire_files.h"
#include "text_records.h"

namespace nfp::photometry {
namespace {

// LM-63-2002 and -2019 allow 256 characters a line; the writer keeps to 80,
// which every version and reader accepts.
constexpr size_t kMaxIesLine = 256;
constexpr size_t kWriteLineWidth = 80;
// Angle counts: a 0.1 degree grid over the whole sphere has 1801 x 3601.
constexpr long kMaxAngles = 3601;

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.7g", v);
  return buffer;
}

// Appends `values` as one record: lines of at most kWriteLineWidth
// characters, single spaces, CR LF.
void AppendRecord(std::string* out, const std::vector<std::string>& values) {
  std::string line;
  for (const std::string& v : values) {
    if (!line.empty() && line.size() + 1 + v.size() > kWriteLineWidth) {
      *out += line + "\r\n";
      line.clear();
    }
    if (!line.empty()) line += ' ';
    line += v;
  }
  *out += line + "\r\n";
}

std::string Keyword(const std::string& key, const std::string& value) {
  // Keyword text must not start a TILT= line or break a line.
  std::string clean;
  for (char c : value) clean += (c == '\r' || c == '\n') ? ' ' : c;
  if (clean.find("TILT") != std::string::npos) clean = "(text removed: it contained TILT)";
  std::string line = "[" + key + "] " + clean;
  if (line.size() > kWriteLineWidth) line.resize(kWriteLineWidth);
  return line + "\r\n";
}

}  // namespace

std::string WriteIes(const IntensityTable& table, const LuminaireInfo& info, IesVersion version) {
  NFP_CHECK(!table.c_deg.empty() && !table.gamma_deg.empty());
  std::string out = version == IesVersion::k2019 ? "IES:LM-63-2019\r\n" : "IESNA:LM-63-2002\r\n";
  out += Keyword("TEST", info.test_report);
  out += Keyword("TESTLAB", info.test_lab);
  out += Keyword("ISSUEDATE", info.issue_date);
  out += Keyword("MANUFAC", info.manufacturer);
  out += Keyword("LUMINAIRE", info.luminaire);
  if (version == IesVersion::k2019)
    out += Keyword("FILEGENINFO", info.simulated ? "far field of a light field from simulated captures"
                                                 : "far field of a measured near-field light field");
  out += "TILT=NONE\r\n";
  std::vector<double> horizontal = table.c_deg;
  const bool full_circle = table.symmetry == Symmetry::kNone;
  if (full_circle) horizontal.push_back(360.0);
  const size_t nv = table.gamma_deg.size(), nh = horizontal.size();
  AppendRecord(&out, {"1", "-1", "1", std::to_string(nv), std::to_string(nh), "1", "2", Number(info.width_m),
                      Number(info.length_m), Number(info.height_m)});
  const char* generation = version == IesVersion::k2002 ? "1" : info.simulated ? "1.00010" : "1.00000";
  AppendRecord(&out, {"1", generation, "0"});
  std::vector<std::string> values;
  for (double g : table.gamma_deg) values.push_back(Number(g));
  AppendRecord(&out, values);
  values.clear();
  for (double h : horizontal) values.push_back(Number(h));
  AppendRecord(&out, values);
  for (size_t h = 0; h < nh; ++h) {
    const size_t plane = full_circle && h == nh - 1 ? 0 : h;
    values.clear();
    for (size_t g = 0; g < nv; ++g) values.push_back(Number(table.at(plane, g)));
    AppendRecord(&out, values);
  }
  return out;
}

IesFile ParseIes(const std::string& text, const std::string& name) {
  const std::vector<TextLine> lines = SplitLines(text, name, kMaxIesLine);
  auto fail = [&](size_t line, const std::string& field, const std::string& value, const std::string& rule) {
    FailAt(name, line, field, value, rule);
  };
  if (lines.empty()) fail(1, "version", "", "empty file");
  IesFile file;
  const std::string first = Trim(lines[0].text);
  if (first == "IES:LM-63-2019") {
    file.version = IesVersion::k2019;
  } else if (first == "IESNA:LM-63-2002") {
    file.version = IesVersion::k2002;
  } else {
    fail(1, "version", first, "the first line must be IES:LM-63-2019 or IESNA:LM-63-2002");
  }
  size_t i = 1;
  for (; i < lines.size(); ++i) {
    const std::string line = Trim(lines[i].text);
    if (line.rfind("TILT=", 0) == 0) break;
    if (line.empty()) continue;
    if (line[0] != '[') fail(lines[i].number, "keyword", line, "a label line must start with [KEYWORD]");
    const size_t close = line.find(']');
    if (close == std::string::npos || close < 2) fail(lines[i].number, "keyword", line, "unterminated [KEYWORD]");
    const std::string key = line.substr(1, close - 1);
    for (char c : key)
      if (!(std::isupper(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_'))
        fail(lines[i].number, "keyword", key, "keywords are upper-case letters, digits and _");
    const std::string value = Trim(line.substr(close + 1));
    if (key == "MORE") {
      if (file.keywords.empty()) fail(lines[i].number, "keyword", key, "[MORE] must follow another keyword");
      file.keywords.back().second += "\n" + value;
    } else {
      file.keywords.emplace_back(key, value);
    }
  }
  if (i == lines.size()) fail(lines.back().number, "TILT", "", "no TILT= line");
  const std::string tilt = Trim(lines[i].text);
  if (tilt != "TILT=NONE")
    fail(lines[i].number, "TILT", tilt.substr(5), "only TILT=NONE is supported (the tilt of the lamps does not apply)");
  if (file.version == IesVersion::k2019) {
    for (const char* required : {"TEST", "TESTLAB", "ISSUEDATE", "MANUFAC"}) {
      bool found = false;
      for (const auto& kv : file.keywords) found = found || kv.first == required;
      if (!found) fail(lines[0].number, std::string("[") + required + "]", "", "LM-63-2019 requires this keyword");
    }
  }
  Tokens tokens(lines, i + 1, name);
  file.lamps = static_cast<int>(tokens.Integer("number of lamps", 1, 1000000));
  file.lumens_per_lamp = tokens.Number("lumens per lamp");
  if (!(file.lumens_per_lamp == -1.0 || file.lumens_per_lamp > 0.0))
    tokens.FailLast("lumens per lamp", "must be -1 (absolute photometry) or positive");
  file.multiplier = tokens.Number("candela multiplier");
  if (!(file.multiplier > 0.0)) tokens.FailLast("candela multiplier", "must be positive");
  const long nv = tokens.Integer("number of vertical angles", 1, kMaxAngles);
  const long nh = tokens.Integer("number of horizontal angles", 1, kMaxAngles);
  const long type = tokens.Integer("photometric type", 1, 3);
  if (type != 1) tokens.FailLast("photometric type", "only type C (1) is supported");
  file.units = static_cast<int>(tokens.Integer("units type", 1, 2));
  file.width = tokens.Number("width");
  file.length = tokens.Number("length");
  file.height = tokens.Number("height");
  file.ballast_factor = tokens.Number("ballast factor");
  if (!(file.ballast_factor > 0.0)) tokens.FailLast("ballast factor", "must be positive");
  file.file_generation = tokens.Number(file.version == IesVersion::k2019 ? "file generation type" : "future use");
  file.input_watts = tokens.Number("input watts");
  if (file.input_watts < 0.0) tokens.FailLast("input watts", "must not be negative");
  // Before allocating: the file must hold every value it declares.
  const size_t needed = static_cast<size_t>(nv) + nh + static_cast<size_t>(nv) * nh;
  if (tokens.remaining() < needed)
    tokens.FailLast("number of angles", "declares " + std::to_string(needed) + " values after it, the file holds " +
                                            std::to_string(tokens.remaining()));
  std::vector<double> vertical(nv), horizontal(nh);
  for (long v = 0; v < nv; ++v) vertical[v] = tokens.Number("vertical angle " + std::to_string(v + 1));
  for (long h = 0; h < nh; ++h) horizontal[h] = tokens.Number("horizontal angle " + std::to_string(h + 1));
  CheckAscending(vertical, "vertical angles", tokens);
  CheckAscending(horizontal, "horizontal angles", tokens);
  const bool vertical_ok = (vertical.front() == 0.0 || vertical.front() == 90.0) &&
                           (vertical.back() == 90.0 || vertical.back() == 180.0) && vertical.front() < vertical.back() ;
  if (!vertical_ok && !(nv == 1 && vertical.front() == 0.0))
    tokens.FailLast("vertical angles", "type C vertical angles run 0-90, 90-180 or 0-180");
  if (horizontal.front() != 0.0)
    tokens.FailLast("horizontal angles", "must start at 0 (files starting at 90 are not supported)");
  const double last = horizontal.back();
  if (last == 0.0 && nh == 1) {
    file.table.symmetry = Symmetry::kRotational;
  } else if (last == 90.0) {
    file.table.symmetry = Symmetry::kQuadrilateral;
  } else if (last == 180.0) {
    file.table.symmetry = Symmetry::kBilateral;
  } else if (last == 360.0) {
    file.table.symmetry = Symmetry::kNone;
  } else {
    tokens.FailLast("horizontal angles", "the last must be 0, 90, 180 or 360 (it sets the symmetry)");
  }
  const double scale = file.multiplier * file.ballast_factor;
  const size_t stored = file.table.symmetry == Symmetry::kNone ? static_cast<size_t>(nh) - 1 : static_cast<size_t>(nh);
  file.table.gamma_deg = vertical;
  file.table.c_deg.assign(horizontal.begin(), horizontal.begin() + static_cast<long>(stored));
  file.table.candela.resize(stored * nv);
  std::vector<double> c360(nv);
  for (long h = 0; h < nh; ++h)
    for (long v = 0; v < nv; ++v) {
      const double cd = tokens.Number("candela");
      if (cd < 0.0) tokens.FailLast("candela", "must not be negative");
      if (static_cast<size_t>(h) < stored) {
        file.table.candela[h * nv + v] = cd * scale;
      } else {
        c360[v] = cd * scale;
      }
    }
  if (file.table.symmetry == Symmetry::kNone)
    for (long v = 0; v < nv; ++v)
      if (std::abs(c360[v] - file.table.candela[v]) > 1e-6 * std::max(1.0, std::abs(c360[v])))
        tokens.FailLast("candela", "the C = 360 plane must repeat the C = 0 plane");
  tokens.ExpectEnd();
  return file;
}

}  // namespace nfp::photometry
