// nfp export: far-field intensity tables (IES LM-63, EULUMDAT) and ray files
// (TM-25, Zemax binary source files) from .wlf files; the work is
// nfp::photometry::ExportLuminaire and nfp::photometry::ExportRayFile. With
// --compare-rays, the far field of ray files (binned on the table's grid)
// against the .wlf's table and, with --truth-scene, against the tracer's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/data_lookup.h"
#include "cli/progress.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/photometry/export.h"
#include "nfp/photometry/rays.h"
#include "nfp/photometry/truth.h"

namespace nfp::cli {
namespace {

struct ExportArgs {
  std::vector<std::string> inputs, compare_rays;
  std::string ies, ldt, tm25, zemax, ies_version = "2019", angles = "5,2.5", symmetry = "auto";
  std::string truth_scene, truth_angles = "15,5";
  uint64_t rays = 1'000'000, seed = 1;
  int threads = 0, truth_strata = 32, truth_paths = 1;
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

[[noreturn]] void Bad(const std::string& option, const std::string& value, const std::string& rule) {
  ErrorInfo info;
  info.field = option;
  info.value = value;
  info.rule = rule;
  throw Error(info);
}

// Is `step` a whole multiple of `base` (to the decimal steps' rounding)?
bool MultipleOf(double step, double base) {
  const double k = step / base;
  return k >= 1.0 - 1e-9 && std::abs(k - std::round(k)) < 1e-9;
}

// The far field of each --compare-rays file binned on the table's grid,
// against the .wlf's table at every node and, with --truth-scene, both
// against the tracer's intensity at the --truth-angles nodes.
nlohmann::json CompareRays(const ExportArgs& a, const photometry::IntensityTable& wlf_table,
                           const photometry::ExportOptions& options,
                           const std::vector<const codec::CompressedLightField*>& patches,
                           const std::vector<double>& truth_steps) {
  nlohmann::json f;
  std::vector<Eigen::Vector3d> truth_directions;
  std::vector<std::pair<double, double>> truth_nodes;
  std::vector<double> truth;
  if (!a.truth_scene.empty()) {
    const acquisition::Scene scene = acquisition::LoadScene(SceneFile(a.truth_scene, "--truth-scene"));
    for (double c = 0; c < 360.0 - 1e-9; c += truth_steps[0])
      for (double g = 0; g <= 180.0 + 1e-9; g += truth_steps[1]) {
        truth_nodes.emplace_back(c, g);
        truth_directions.push_back(options.frame.Direction(c, g));
      }
    std::vector<Patch> geometry;
    for (const auto* p : patches) geometry.push_back(p->patch());
    photometry::TruthSampling sampling;
    sampling.strata_per_axis = a.truth_strata;
    sampling.paths_per_point = a.truth_paths;
    sampling.threads = a.threads;
    // The scene's own flux through the patches, beside the .wlf's: the
    // spheres' edges make single samples vary by about their mean, so it
    // takes 512^2 strata to bring its noise near 0.3 % (truth_test.cc).
    constexpr int kTrueFluxStrata = 512;
    photometry::TruthSampling flux_sampling = sampling;
    flux_sampling.strata_per_axis = std::max(kTrueFluxStrata, a.truth_strata);
    const double true_flux = photometry::TrueFlux(scene, geometry, flux_sampling);
    if (!(true_flux > 0.0))
      Bad("--truth-scene", a.truth_scene,
          "the scene sends no light through the .wlf's patches: they are not this scene's patches");
    truth = photometry::TrueIntensity(scene, geometry, truth_directions, sampling);
    std::vector<double> wlf_at;
    for (const auto& [c, g] : truth_nodes) wlf_at.push_back(wlf_table.Interpolate(c, g));
    f["truth_directions"] = truth.size();
    f["wlf_relative_rms"] = photometry::RelativeRms(wlf_at, truth);
    f["true_flux_lm"] = true_flux;
  }
  nlohmann::json list = nlohmann::json::array();
  for (const std::string& path : a.compare_rays) {
    const photometry::IntensityTable binned = photometry::RayFileIntensity(path, options.angles, options.frame);
    std::vector<double> ray_values, wlf_values;
    for (size_t c = 0; c < binned.c_deg.size(); ++c)
      for (size_t g = 0; g < binned.gamma_deg.size(); ++g) {
        ray_values.push_back(binned.at(c, g));
        wlf_values.push_back(wlf_table.Interpolate(binned.c_deg[c], binned.gamma_deg[g]));
      }
    const photometry::LuminousRayReader reader(path);
    nlohmann::json r;
    r["file"] = path;
    r["format"] = reader.format();
    r["rays"] = reader.rays();
    r["bytes"] = std::filesystem::file_size(path);
    r["table_flux_lm"] = photometry::TableFlux(binned);
    r["max_candela"] = binned.MaxCandela();
    r["wlf_relative_difference_rms"] = photometry::RelativeRms(ray_values, wlf_values);
    if (!truth.empty()) {
      std::vector<double> at;
      for (const auto& [c, g] : truth_nodes) at.push_back(binned.Interpolate(c, g));
      r["relative_rms"] = photometry::RelativeRms(at, truth);
    }
    list.push_back(r);
  }
  f["rays"] = list;
  return f;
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
  rays.zemax_path = a.zemax;
  rays.rays = a.rays;
  rays.seed = a.seed;
  rays.threads = a.threads;
  rays.simulated = !a.measured;
  // Before reading anything: every option's error names it.
  const bool ray_files = !a.tm25.empty() || !a.zemax.empty();
  const bool compare = !a.compare_rays.empty();
  const bool tables = !a.ies.empty() || !a.ldt.empty() || compare;
  if (!tables && !ray_files) Bad("--ies/--ldt/--tm25/--zemax-ray", "", "name at least one output file (or --compare-rays)");
  if (tables) options.Validate();
  if (ray_files) rays.Validate();
  // An output whose directory is missing would fail after the others are written.
  for (const auto& [option, path] : {std::pair{"--ies", &a.ies}, {"--ldt", &a.ldt}, {"--tm25", &a.tm25}, {"--zemax-ray", &a.zemax}}) {
    const std::filesystem::path dir = std::filesystem::path(*path).parent_path();
    if (!path->empty() && !dir.empty() && !std::filesystem::is_directory(dir))
      Bad(option, *path, "its directory " + dir.string() + " does not exist");
  }
  if (!a.zemax.empty() && (a.zemax == a.ies || a.zemax == a.ldt)) Bad("--zemax-ray", a.zemax, "must not be another output");
  if (!a.tm25.empty() && (a.tm25 == a.ies || a.tm25 == a.ldt)) Bad("--tm25", a.tm25, "must not be another output");
  std::vector<double> truth_steps;
  if (!a.truth_scene.empty()) {
    if (!compare) Bad("--truth-scene", a.truth_scene, "needs --compare-rays (the far field it is compared with)");
    truth_steps = ParseList(a.truth_angles, 2, "--truth-angles");
    if (!MultipleOf(truth_steps[0], steps[0]) || !MultipleOf(truth_steps[1], steps[1]))
      Bad("--truth-angles", a.truth_angles, "each step must be a whole multiple of the --angles step (" + a.angles + ")");
    photometry::TruthSampling sampling;
    sampling.strata_per_axis = a.truth_strata;
    sampling.paths_per_point = a.truth_paths;
    try {
      sampling.Validate();
    } catch (const Error& e) {  // named by the option that set it
      Bad(e.info().field == "strata_per_axis" ? "--truth-strata" : "--truth-paths", e.info().value, e.info().rule);
    }
  }
  for (const std::string& path : a.compare_rays) {
    if (path == a.tm25 || path == a.zemax) Bad("--compare-rays", path, "is the ray file this command writes");
    try {
      (void)photometry::LuminousRayReader(path);  // its header, before anything is written
    } catch (const Error& e) {
      Bad("--compare-rays", path, e.what());
    }
  }
  if (!a.truth_scene.empty()) (void)SceneFile(a.truth_scene, "--truth-scene");
  std::vector<codec::CompressedLightField> fields;
  fields.reserve(a.inputs.size());
  for (const std::string& path : a.inputs) fields.push_back(codec::ReadWlf(path));
  std::vector<const codec::CompressedLightField*> patches;
  for (const auto& f : fields) patches.push_back(&f);
  nlohmann::json j;
  if (tables) {
    options.info.luminaire = fields.front().patch().name;
    options.info.issue_date.clear();  // ExportLuminaire writes today's date
    photometry::ExportSummary s;
    if (compare) {
      // The comparison first, on the table alone: if it fails, nothing is written.
      photometry::ExportOptions summary_only = options;
      summary_only.ies_path.clear();
      summary_only.ldt_path.clear();
      s = photometry::ExportLuminaire(patches, a.inputs, summary_only);
      j["far_field"] = CompareRays(a, s.table, options, patches, truth_steps);
      j["far_field"]["wlf_flux_lm"] = s.wlf_flux_lm;
    }
    if (!compare || !a.ies.empty() || !a.ldt.empty()) s = photometry::ExportLuminaire(patches, a.inputs, options);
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
  if (ray_files) {
    rays.source_name = fields.front().patch().name;
    std::unique_ptr<ProgressBar> bar;
    if (!a.json) bar = std::make_unique<ProgressBar>("rays", static_cast<int64_t>(a.rays));
    if (bar) rays.progress = [&bar](uint64_t done, uint64_t) { bar->Update(static_cast<int64_t>(done)); };
    const photometry::RayExportSummary r = photometry::ExportRayFile(patches, a.inputs, rays);
    bar.reset();
    if (!a.tm25.empty())
      j["tm25"] = {{"file", a.tm25},        {"rays", r.rays},
                   {"bytes", r.file_bytes}, {"ray_flux_lm", r.ray_flux_lm},
                   {"wlf_flux_lm", r.wlf_flux_lm}, {"dropped_lm", r.dropped_lm},
                   {"tristimulus", r.tristimulus}, {"seed", a.seed}};
    if (!a.zemax.empty())
      j["zemax"] = {{"file", a.zemax},         {"rays", r.rays},
                    {"bytes", r.zemax_file_bytes}, {"ray_flux_lm", r.ray_flux_lm},
                    {"wlf_flux_lm", r.wlf_flux_lm}, {"dropped_lm", r.dropped_lm}, {"seed", a.seed}};
    if (!a.json) {
      std::printf("nfp export: %llu rays (%s), %.2f lm in the rays, %.2f lm in the .wlf (%.3f lm in negative or "
                  "out-of-disk cells, never drawn)\n",
                  static_cast<unsigned long long>(r.rays), r.tristimulus ? "luminous flux and tristimulus X, Z"
                                                                         : "luminous flux",
                  r.ray_flux_lm, r.wlf_flux_lm, r.dropped_lm);
      if (!a.tm25.empty())
        std::printf("  wrote %s (TM-25, %llu bytes)\n", a.tm25.c_str(), static_cast<unsigned long long>(r.file_bytes));
      if (!a.zemax.empty())
        std::printf("  wrote %s (Zemax binary source file, lumens and mm, %llu bytes)\n", a.zemax.c_str(),
                    static_cast<unsigned long long>(r.zemax_file_bytes));
    }
  }
  if (!a.json && j.contains("far_field")) {
    const nlohmann::json& f = j["far_field"];
    std::printf("nfp export: far field of the ray files on the table's %s grid\n", a.angles.c_str());
    if (f.contains("wlf_relative_rms"))
      std::printf("  against the tracer's truth at %zu directions: .wlf table %.2f %% RMS; flux %.2f lm in the .wlf, "
                  "%.2f lm from the scene (%+.2f %%)\n",
                  f["truth_directions"].get<size_t>(), 100 * f["wlf_relative_rms"].get<double>(),
                  f["wlf_flux_lm"].get<double>(), f["true_flux_lm"].get<double>(),
                  100 * (f["wlf_flux_lm"].get<double>() / f["true_flux_lm"].get<double>() - 1));
    for (const auto& r : f["rays"]) {
      std::printf("  %s (%s, %llu rays): %.2f %% RMS from the .wlf's table, flux %.2f lm", r["file"].get<std::string>().c_str(),
                  r["format"].get<std::string>().c_str(), static_cast<unsigned long long>(r["rays"].get<uint64_t>()),
                  100 * r["wlf_relative_difference_rms"].get<double>(), r["table_flux_lm"].get<double>());
      if (r.contains("relative_rms")) std::printf(", %.2f %% RMS against the truth", 100 * r["relative_rms"].get<double>());
      std::printf("\n");
    }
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
  app.add_option("--zemax-ray", a->zemax,
                 "write a Zemax OpticStudio / Radiant ProSource binary source file (.dat), the same rays as --tm25");
  app.add_option("--rays", a->rays, "rays in the ray file(s) (default 1000000; 1 to 10^9)");
  app.add_option("--compare-rays", a->compare_rays,
                 "far field of these ray files (TM-25 or Zemax) binned on the --angles grid against the .wlf's table "
                 "(repeat for several)");
  app.add_option("--truth-scene", a->truth_scene,
                 "with --compare-rays: also against the tracer's far field of this scene (lamp, spheres, room, FILE.yaml)");
  app.add_option("--truth-angles", a->truth_angles, "truth: C_STEP,GAMMA_STEP of its directions (default 15,5)");
  app.add_option("--truth-strata", a->truth_strata, "truth: n^2 points per patch and direction (default 32)");
  app.add_option("--truth-paths", a->truth_paths, "truth: paths per point (default 1)");
  app.add_option("--seed", a->seed, "the rays' random seed (the same seed gives the same file)");
  app.add_option("--threads", a->threads, "threads drawing rays and tracing the truth (0: all cores; the file does not depend on it)");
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
