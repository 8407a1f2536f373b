// nfp export: far-field intensity tables (IES LM-63, EULUMDAT) and TM-25
// ray files from .wlf files; the work is nfp::photometry::ExportLuminaire
// and nfp::photometry::ExportRayFile.
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/progress.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/photometry/export.h"
#include "nfp/photometry/rays.h"

namespace nfp::cli {
namespace {

struct ExportArgs {
  std::vector<std::string> inputs;
  std::string ies, ldt, tm25, ies_version = "2019", angles = "5,2.5", symmetry = "auto";
  uint64_t rays = 1'000'000, seed = 1;
  int threads = 0;
  std::string nadir = "0,0,-1", c0 = "1,0,0";
  double symmetry_tolerance = 0.01;
  bool measured = false, json = false;
};

std::vector<double> ParseList(const std::string& text, size_t count, const std::string& option) {
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v)) out.clear(), out.resize(count + 1);
    else out.push_back(v);
  }
  if (out.size() != count) {
    ErrorInfo info;
    info.field = option;
    info.value = text;
    info.rule = "expected " + std::to_string(count) + " comma-separated numbers";
    throw Error(info);
  }
  return out;
}

Eigen::Vector3d ParseVector(const std::string& text, const std::string& option) {
  const std::vector<double> v = ParseList(text, 3, option);
  const Eigen::Vector3d d(v[0], v[1], v[2]);
  if (!(d.norm() > 0.0)) {
    ErrorInfo info;
    info.field = option;
    info.value = text;
    info.rule = "must not be zero";
    throw Error(info);
  }
  return d.normalized();
}

int RunExport(const ExportArgs& a) {
  photometry::ExportOptions options;
  options.ies_path = a.ies;
  options.ldt_path = a.ldt;
  if (a.ies_version != "2019" && a.ies_version != "2002") {
    ErrorInfo info;
    info.field = "--ies-version";
    info.value = a.ies_version;
    info.rule = "must be 2019 or 2002";
    throw Error(info);
  }
  options.ies_version = a.ies_version == "2002" ? photometry::IesVersion::k2002 : photometry::IesVersion::k2019;
  const std::vector<double> steps = ParseList(a.angles, 2, "--angles");
  options.angles.c_step_deg = steps[0];
  options.angles.gamma_step_deg = steps[1];
  options.frame.nadir = ParseVector(a.nadir, "--nadir");
  options.frame.c0 = ParseVector(a.c0, "--c0");
  options.symmetry = a.symmetry;
  options.symmetry_tolerance = a.symmetry_tolerance;
  options.simulated = !a.measured;
  photometry::RayExportOptions rays;
  rays.path = a.tm25;
  rays.rays = a.rays;
  rays.seed = a.seed;
  rays.threads = a.threads;
  rays.simulated = !a.measured;
  // Before reading anything: every option's error names it.
  const bool tables = !a.ies.empty() || !a.ldt.empty();
  if (!tables && a.tm25.empty()) {
    ErrorInfo info;
    info.field = "--ies/--ldt/--tm25";
    info.rule = "name at least one output file";
    throw Error(info);
  }
  if (tables) options.Validate();
  if (!a.tm25.empty()) rays.Validate();
  std::vector<codec::CompressedLightField> fields;
  fields.reserve(a.inputs.size());
  for (const std::string& path : a.inputs) fields.push_back(codec::ReadWlf(path));
  std::vector<const codec::CompressedLightField*> patches;
  for (const auto& f : fields) patches.push_back(&f);
  nlohmann::json j;
  if (tables) {
    options.info.luminaire = fields.front().patch().name;
    options.info.issue_date.clear();  // ExportLuminaire writes today's date
    const photometry::ExportSummary s = photometry::ExportLuminaire(patches, a.inputs, options);
    const double quadrature = std::abs(s.table_flux_lm - s.fine_table_flux_lm);
    j["symmetry"] = photometry::SymmetryName(s.table.symmetry);
    j["symmetry_detected"] = photometry::SymmetryName(s.symmetry.symmetry);
    j["bilateral_relative_rms"] = s.symmetry.bilateral_relative_rms;
    j["quadrilateral_relative_rms"] = s.symmetry.quadrilateral_relative_rms;
    j["rotational_relative_rms"] = s.symmetry.rotational_relative_rms;
    j["c_planes"] = s.table.c_deg.size();
    j["gamma_angles"] = s.table.gamma_deg.size();
    j["max_candela"] = s.max_candela;
    j["wlf_flux_lm"] = s.wlf_flux_lm;
    j["table_flux_lm"] = s.table_flux_lm;
    j["fine_table_flux_lm"] = s.fine_table_flux_lm;
    std::vector<std::string> written;
    for (const auto& p : s.written) written.push_back(p.string());
    j["written"] = written;
    if (!a.json) {
      std::printf("nfp export: %zu patch(es), %zu C planes x %zu gamma angles, symmetry %s (detected %s: "
                  "bilateral %.2f %%, quadrilateral %.2f %%, rotational %.2f %% relative RMS)\n",
                  patches.size(), s.table.c_deg.size(), s.table.gamma_deg.size(),
                  photometry::SymmetryName(s.table.symmetry), photometry::SymmetryName(s.symmetry.symmetry),
                  100 * s.symmetry.bilateral_relative_rms, 100 * s.symmetry.quadrilateral_relative_rms,
                  100 * s.symmetry.rotational_relative_rms);
      std::printf("  peak %.1f cd; flux %.2f lm from the table, %.2f lm from the .wlf (%+.3f %%); "
                  "quadrature error about %.3f %% (table at half the steps: %.2f lm)\n",
                  s.max_candela, s.table_flux_lm, s.wlf_flux_lm, 100 * (s.table_flux_lm / s.wlf_flux_lm - 1),
                  100 * quadrature / s.wlf_flux_lm, s.fine_table_flux_lm);
      for (const auto& p : s.written) std::printf("  wrote %s\n", p.string().c_str());
    }
  }
  if (!a.tm25.empty()) {
    rays.source_name = fields.front().patch().name;
    std::unique_ptr<ProgressBar> bar;
    if (!a.json) bar = std::make_unique<ProgressBar>("rays", static_cast<int64_t>(a.rays));
    if (bar) rays.progress = [&bar](uint64_t done, uint64_t) { bar->Update(static_cast<int64_t>(done)); };
    const photometry::RayExportSummary r = photometry::ExportRayFile(patches, a.inputs, rays);
    bar.reset();
    j["tm25"] = {{"file", a.tm25},        {"rays", r.rays},
                 {"bytes", r.file_bytes}, {"ray_flux_lm", r.ray_flux_lm},
                 {"wlf_flux_lm", r.wlf_flux_lm}, {"dropped_lm", r.dropped_lm},
                 {"tristimulus", r.tristimulus}, {"seed", a.seed}};
    if (!a.json)
      std::printf("nfp export: %llu rays (%s), %.2f lm in the rays, %.2f lm in the .wlf (%.3f lm in negative or "
                  "out-of-disk cells, never drawn)\n  wrote %s (%llu bytes)\n",
                  static_cast<unsigned long long>(r.rays), r.tristimulus ? "luminous flux and tristimulus X, Z"
                                                                         : "luminous flux",
                  r.ray_flux_lm, r.wlf_flux_lm, r.dropped_lm, a.tm25.c_str(),
                  static_cast<unsigned long long>(r.file_bytes));
  }
  if (a.json) std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace

void SetupExport(CLI::App& app, Run& run) {
  auto a = std::make_shared<ExportArgs>();
  app.add_option("inputs", a->inputs, ".wlf file(s): the luminaire's patches, summed")->required();
  app.add_option("--ies", a->ies, "write an IES LM-63 file");
  app.add_option("--ldt", a->ldt, "write a EULUMDAT file");
  app.add_option("--tm25", a->tm25, "write an ANSI/IES TM-25-13 ray file");
  app.add_option("--rays", a->rays, "rays in the TM-25 file (default 1000000; 1 to 10^9)");
  app.add_option("--seed", a->seed, "the rays' random seed (the same seed gives the same file)");
  app.add_option("--threads", a->threads, "threads drawing rays (0: all cores; the file does not depend on it)");
  app.add_option("--ies-version", a->ies_version, "2019 (default) or 2002");
  app.add_option("--angles", a->angles, "C_STEP,GAMMA_STEP in degrees (default 5,2.5)");
  app.add_option("--symmetry", a->symmetry, "auto (from the data), none, bilateral, quadrilateral, rotational");
  app.add_option("--symmetry-tolerance", a->symmetry_tolerance, "relative RMS mirror difference that counts as symmetric");
  app.add_option("--nadir", a->nadir, "gamma = 0 direction X,Y,Z in the luminaire frame (default 0,0,-1)");
  app.add_option("--c0", a->c0, "C = 0 direction X,Y,Z (default 1,0,0)");
  app.add_flag("--measured", a->measured, "the .wlf comes from a real rig (LM-63-2019 generation type 1.00000, TM-25 creation method 1)");
  app.add_flag("--json", a->json, "print the summary as JSON");
  app.callback([&run, a] { run = [a] { return RunExport(*a); }; });
}

}  // namespace nfp::cli
