#include "nfp/photometry/export.h"

#include <algorithm>
#include <ctime>
#include <limits>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::photometry {
namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& value, const std::string& rule) {
  ErrorInfo info;
  info.field = field;
  info.value = value;
  info.rule = rule;
  throw Error(info);
}

// Extent of the patches' corners along `axis`.
double Extent(const std::vector<const codec::CompressedLightField*>& patches, const Eigen::Vector3d& axis) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* field : patches)
    for (double u : {0.0, 1.0})
      for (double v : {0.0, 1.0}) {
        const double x = field->patch().PointAt(u, v).dot(axis);
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
  return hi - lo;
}

}  // namespace

void ExportOptions::Validate() const {
  angles.Validate("--angles");
  frame.Validate("--nadir/--c0");
  if (symmetry != "auto") ParseSymmetry(symmetry, "--symmetry");
  if (!(symmetry_tolerance >= 0.0 && symmetry_tolerance <= 1.0))
    Fail("--symmetry-tolerance", std::to_string(symmetry_tolerance), "must be in [0, 1]");
}

ExportSummary ExportLuminaire(const std::vector<const codec::CompressedLightField*>& patches,
                              const std::vector<std::string>& names, const ExportOptions& options) {
  options.Validate();
  ExportSummary summary;
  const IntensityTable full = FarFieldTable(patches, names, options.angles, options.frame);
  summary.symmetry = DetectSymmetry(full, options.symmetry_tolerance);
  const Symmetry symmetry = options.symmetry == "auto" ? summary.symmetry.symmetry
                                                       : ParseSymmetry(options.symmetry, "--symmetry");
  summary.table = ReduceToSymmetry(full, symmetry);
  summary.table_flux_lm = TableFlux(summary.table);
  AngleGrid fine = options.angles;
  fine.c_step_deg /= 2;
  fine.gamma_step_deg /= 2;
  summary.fine_table_flux_lm = TableFlux(FarFieldTable(patches, names, fine, options.frame));
  summary.wlf_flux_lm = FarFieldIntensity(patches, names).flux_lm();
  summary.max_candela = summary.table.MaxCandela();
  if (!(summary.table_flux_lm > 0.0))
    Fail("patches", "", "the luminaire emits no light in the table's directions: nothing to export");

  LuminaireInfo info = options.info;
  info.simulated = options.simulated;
  if (info.issue_date.empty()) {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char date[16];
    std::strftime(date, sizeof date, "%Y-%m-%d", &utc);
    info.issue_date = date;
  }
  info.length_m = Extent(patches, options.frame.c0);
  info.width_m = Extent(patches, options.frame.c90());
  info.height_m = Extent(patches, options.frame.nadir);
  info.flux_lm = summary.table_flux_lm;
  // Build every file before writing any, so a failure writes nothing.
  std::vector<std::pair<std::filesystem::path, std::string>> files;
  if (!options.ies_path.empty()) files.emplace_back(options.ies_path, WriteIes(summary.table, info, options.ies_version));
  if (!options.ldt_path.empty()) {
    info.file_name = options.ldt_path.filename().string();
    files.emplace_back(options.ldt_path, WriteEulumdat(summary.table, info));
  }
  for (const auto& [path, bytes] : files) {
    WriteFileAtomic(path, bytes);
    summary.written.push_back(path);
  }
  return summary;
}

}  // namespace nfp::photometry
