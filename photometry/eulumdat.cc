// EULUMDAT (.ldt): one value a line, 26 fixed header lines, six per lamp
// set, ten direct ratios, the C and gamma angles, then cd/klm for the C
// planes the symmetry indicator implies.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "nfp/core/error.h"
#include "nfp/photometry/luminaire_files.h"
#include "text_records.h"

namespace nfp::photometry {
namespace {

// The format's widest line is the 78-character company line; 256 leaves
// room for files in the wild without letting a line grow unbounded.
constexpr size_t kMaxLdtLine = 256;
constexpr size_t kMaxLdtText = 78;
constexpr long kMaxPlanes = 3600;  // 0.1 degree C planes
constexpr long kMaxGamma = 1801;   // 0.1 degree gamma
constexpr long kMaxLampSets = 20;  // the format's own limit

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.7g", v);
  return buffer;
}

std::string Text(const std::string& s) {
  std::string out;
  for (char c : s) out += (c == '\r' || c == '\n') ? ' ' : c;
  if (out.size() > kMaxLdtText) out.resize(kMaxLdtText);
  return out;
}

int Isym(Symmetry s) {
  switch (s) {
    case Symmetry::kNone: return 0;
    case Symmetry::kRotational: return 1;
    case Symmetry::kBilateral: return 2;
    case Symmetry::kQuadrilateral: return 4;
  }
  return 0;
}

// Share of the table's flux below the horizon (gamma < 90), percent.
double DownwardPercent(const IntensityTable& table) {
  IntensityTable lower = table;
  for (size_t c = 0; c < table.c_deg.size(); ++c)
    for (size_t g = 0; g < table.gamma_deg.size(); ++g)
      if (table.gamma_deg[g] > 90.0) lower.candela[c * table.gamma_deg.size() + g] = 0.0;
  const double total = TableFlux(table);
  return total > 0.0 ? 100.0 * TableFlux(lower) / total : 0.0;
}

class Lines {
 public:
  Lines(const std::vector<TextLine>& lines, const std::string& name) : lines_(lines), name_(name) {}
  std::string Text(const std::string& field) { return Trim(Next(field).text); }
  double Number(const std::string& field) {
    const TextLine& line = Next(field);
    double v = 0.0;
    if (!ParseNumber(line.text, true, &v)) FailAt(name_, line.number, field, Trim(line.text), "not a finite number");
    return v;
  }
  long Integer(const std::string& field, long lo, long hi) {
    const double v = Number(field);
    if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
      Fail(field, "must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<long>(v);
  }
  [[noreturn]] void Fail(const std::string& field, const std::string& rule) const {
    const size_t at = next_ == 0 ? 0 : next_ - 1;
    FailAt(name_, at < lines_.size() ? lines_[at].number : 1, field, at < lines_.size() ? Trim(lines_[at].text) : "",
           rule);
  }
  size_t remaining() const { return lines_.size() - next_; }
  void ExpectEnd() const {
    for (size_t i = next_; i < lines_.size(); ++i)
      if (!Trim(lines_[i].text).empty())
        FailAt(name_, lines_[i].number, "end of data", Trim(lines_[i].text), "lines after the last intensity");
  }

 private:
  const TextLine& Next(const std::string& field) {
    if (next_ == lines_.size())
      FailAt(name_, lines_.empty() ? 1 : lines_.back().number, field, "", "the file ends before this line");
    return lines_[next_++];
  }
  const std::vector<TextLine>& lines_;
  std::string name_;
  size_t next_ = 0;
};

}  // namespace

std::string WriteEulumdat(const IntensityTable& table, const LuminaireInfo& info) {
  NFP_CHECK(info.flux_lm > 0.0);
  NFP_CHECK(table.gamma_deg.size() >= 2);
  const size_t ng = table.gamma_deg.size();
  // Mc C planes over the circle, Dc apart; rotational tables have one plane.
  const double dc = table.c_deg.size() > 1 ? table.c_deg[1] - table.c_deg[0] : 0.0;
  const long mc = table.symmetry == Symmetry::kRotational ? 1 : std::lround(360.0 / dc);
  const double dg = table.gamma_deg[1] - table.gamma_deg[0];
  std::vector<std::string> l;
  l.push_back(Text(info.test_lab));
  l.push_back(table.symmetry == Symmetry::kRotational ? "1" : "3");
  l.push_back(std::to_string(Isym(table.symmetry)));
  l.push_back(std::to_string(mc));
  l.push_back(Number(dc));
  l.push_back(std::to_string(ng));
  l.push_back(Number(dg));
  l.push_back(Text(info.test_report));
  l.push_back(Text(info.luminaire));
  l.push_back(Text(info.luminaire));
  l.push_back(Text(info.file_name));
  l.push_back(Text(info.issue_date));
  l.push_back(Number(info.length_m * 1000.0));
  l.push_back(Number(info.width_m * 1000.0));
  l.push_back(Number(info.height_m * 1000.0));
  l.push_back(Number(info.length_m * 1000.0));
  l.push_back(Number(info.width_m * 1000.0));
  for (int i = 0; i < 4; ++i) l.push_back(Number(info.height_m * 1000.0));
  l.push_back(Number(DownwardPercent(table)));
  l.push_back("100");  // LORL: the lamp flux is the luminaire's own (absolute photometry)
  l.push_back("1");    // conversion factor
  l.push_back("0");    // tilt during measurement
  l.push_back("1");    // lamp sets
  l.push_back("1");
  l.push_back(Text(info.simulated ? "simulated near-field light field" : "measured near-field light field"));
  l.push_back(Number(info.flux_lm));
  l.push_back("");  // colour appearance: not measured
  l.push_back("");  // colour rendering group: not measured
  l.push_back("0");  // watts: not measured
  for (int i = 0; i < 10; ++i) l.push_back("0");  // direct ratios: not computed (docs/photometry.md)
  for (long c = 0; c < mc; ++c) l.push_back(Number(static_cast<double>(c) * dc));
  for (double g : table.gamma_deg) l.push_back(Number(g));
  const double per_klm = 1000.0 / info.flux_lm;
  for (size_t c = 0; c < table.c_deg.size(); ++c)
    for (size_t g = 0; g < ng; ++g) l.push_back(Number(table.at(c, g) * per_klm));
  std::string out;
  for (const std::string& s : l) out += s + "\r\n";
  return out;
}

EulumdatFile ParseEulumdat(const std::string& text, const std::string& name) {
  const std::vector<TextLine> all = SplitLines(text, name, kMaxLdtLine);
  Lines in(all, name);
  EulumdatFile f;
  f.company = in.Text("company");
  f.type_indicator = static_cast<int>(in.Integer("Ityp", 0, 3));
  f.symmetry_indicator = static_cast<int>(in.Integer("Isym", 0, 4));
  if (f.symmetry_indicator == 3) in.Fail("Isym", "symmetry to the C90-C270 plane alone (3) is not supported");
  const long mc = in.Integer("Mc", 1, kMaxPlanes);
  const double dc = in.Number("Dc");
  const long ng = in.Integer("Ng", 2, kMaxGamma);
  const double dg = in.Number("Dg");
  if (dc < 0.0 || dg < 0.0) in.Fail("Dg", "distances between planes must not be negative");
  f.report_number = in.Text("measurement report number");
  f.luminaire_name = in.Text("luminaire name");
  f.luminaire_number = in.Text("luminaire number");
  f.file_name = in.Text("file name");
  f.date_user = in.Text("date/user");
  f.luminaire_length_mm = in.Number("luminaire length");
  f.luminaire_width_mm = in.Number("luminaire width");
  f.luminaire_height_mm = in.Number("luminaire height");
  f.area_length_mm = in.Number("luminous area length");
  f.area_width_mm = in.Number("luminous area width");
  for (const char* plane : {"C0", "C90", "C180", "C270"}) in.Number(std::string("luminous area height ") + plane);
  f.downward_flux_fraction_percent = in.Number("DFF");
  f.light_output_ratio_percent = in.Number("LORL");
  f.conversion_factor = in.Number("conversion factor");
  if (!(f.conversion_factor > 0.0)) in.Fail("conversion factor", "must be positive");
  f.tilt_deg = in.Number("tilt");
  const long sets = in.Integer("number of lamp sets", 1, kMaxLampSets);
  for (long s = 0; s < sets; ++s) {
    const std::string p = "lamp set " + std::to_string(s + 1) + " ";
    EulumdatFile::LampSet set;
    // Negative lamp counts mark absolute photometry in some writers.
    set.lamps = static_cast<int>(in.Integer(p + "number of lamps", -1000000, 1000000));
    set.type = in.Text(p + "type");
    set.flux_lm = in.Number(p + "flux");
    if (s == 0 && !(set.flux_lm > 0.0)) in.Fail(p + "flux", "must be positive: intensities are per 1000 lm of it");
    set.colour = in.Text(p + "colour appearance");
    set.colour_rendering = in.Text(p + "colour rendering");
    set.watts = in.Number(p + "wattage");
    f.lamp_sets.push_back(set);
  }
  for (double& dr : f.direct_ratios) dr = in.Number("direct ratio");
  // Stored planes per Isym (0: all Mc; 1: one; 2: C0-C180; 4: C0-C90).
  long stored = mc;
  if (f.symmetry_indicator == 1) stored = 1;
  if (f.symmetry_indicator == 2) stored = mc / 2 + 1;
  if (f.symmetry_indicator == 4) stored = mc / 4 + 1;
  if ((f.symmetry_indicator == 2 && mc % 2) || (f.symmetry_indicator == 4 && mc % 4))
    in.Fail("Mc", "must be a multiple of " + std::string(f.symmetry_indicator == 2 ? "2" : "4") + " for this Isym");
  const size_t needed = static_cast<size_t>(mc) + ng + static_cast<size_t>(stored) * ng;
  if (in.remaining() < needed)
    in.Fail("Mc", "declares " + std::to_string(needed) + " lines of angles and intensities, the file has " +
                      std::to_string(in.remaining()));
  std::vector<double> c(mc), gamma(ng);
  for (long i = 0; i < mc; ++i) {
    c[i] = in.Number("C angle " + std::to_string(i + 1));
    if (c[i] < 0.0 || c[i] >= 360.0 || (i > 0 && !(c[i] > c[i - 1])))
      in.Fail("C angle " + std::to_string(i + 1), "C angles ascend in [0, 360)");
  }
  for (long i = 0; i < ng; ++i) {
    gamma[i] = in.Number("gamma angle " + std::to_string(i + 1));
    if (gamma[i] < 0.0 || gamma[i] > 180.0 || (i > 0 && !(gamma[i] > gamma[i - 1])))
      in.Fail("gamma angle " + std::to_string(i + 1), "gamma angles ascend in [0, 180]");
  }
  if (c[0] != 0.0) in.Fail("C angle 1", "must be 0");
  const double end_plane = f.symmetry_indicator == 2 ? 180.0 : f.symmetry_indicator == 4 ? 90.0 : -1.0;
  if (end_plane > 0.0 && std::abs(c[stored - 1] - end_plane) > 1e-6)
    in.Fail("C angles", "the last stored plane for this Isym must be C" + Number(end_plane));
  IntensityTable& t = f.table;
  t.symmetry = f.symmetry_indicator == 0   ? Symmetry::kNone
               : f.symmetry_indicator == 1 ? Symmetry::kRotational
               : f.symmetry_indicator == 2 ? Symmetry::kBilateral
                                           : Symmetry::kQuadrilateral;
  t.c_deg.assign(c.begin(), c.begin() + stored);
  t.gamma_deg = gamma;
  t.candela.resize(static_cast<size_t>(stored) * ng);
  const double scale = f.lamp_sets[0].flux_lm / 1000.0 * f.conversion_factor;
  for (size_t i = 0; i < t.candela.size(); ++i) {
    const double v = in.Number("intensity " + std::to_string(i + 1));
    if (v < 0.0) in.Fail("intensity " + std::to_string(i + 1), "must not be negative");
    t.candela[i] = v * scale;
  }
  in.ExpectEnd();
  return f;
}

}  // namespace nfp::photometry
