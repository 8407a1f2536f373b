#include "nfp/pipeline/config.h"

#include <array>
#include <charconv>
#include <cmath>

#include "nfp/core/error.h"
#include "nfp/io/yaml.h"
#include "nfp/photometry/intensity.h"
#include "nfp/photometry/rays.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;

// In resample::Method's order.
constexpr std::array<const char*, 4> kMethodNames = {"nearest", "interpolate", "splat", "depth"};
constexpr std::array<const char*, 6> kBudgetNames = {"auto", "lossless", "relative_rms", "rms", "bytes", "count"};
constexpr std::array<const char*, 4> kQuantizationNames = {"none", "auto", "bits", "step"};

std::vector<std::string> Names(const auto& names) { return {std::begin(names), std::end(names)}; }

int IndexOf(const auto& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (name == names[i]) return static_cast<int>(i);
  }
  return -1;
}

// An optional choice: `fallback` when absent.
std::string ChoiceOr(const io::YamlMap& m, const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& choices) {
  return m.Has(key) ? m.Choice(key, choices) : fallback;
}

bool IsPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

int AxisSize(const io::YamlMap& grid, const std::string& key) {
  const int n = grid.Integer(key, 1, 1 << kMaxAxisLog2);
  if (!IsPowerOfTwo(n)) grid.Fail(key, "must be a power of two");
  return n;
}

// Budget values that must be positive whole numbers (bytes, count).
bool NeedsWholeValue(BudgetChoice::Kind k) {
  return k == BudgetChoice::Kind::kBytes || k == BudgetChoice::Kind::kCount;
}

void CheckBudgetValue(const BudgetChoice& b, const std::string& field, const std::string& file) {
  using K = BudgetChoice::Kind;
  if (b.kind == K::kAuto || b.kind == K::kLossless) return;
  const bool ok = std::isfinite(b.value) && b.value > 0 &&
                  (b.kind != K::kRelativeRms || b.value < 1) &&
                  (!NeedsWholeValue(b.kind) || (b.value == std::floor(b.value) && b.value < 1e15));
  if (!ok) {
    throw Error({.file = file, .field = field, .value = std::to_string(b.value),
                 .rule = std::string("a ") + BudgetKindName(b.kind) +
                         " budget must be positive" +
                         (b.kind == K::kRelativeRms ? " and below 1" : "") +
                         (NeedsWholeValue(b.kind) ? " and whole" : "")});
  }
}

PipelineConfig FromYaml(const io::YamlMap& m) {
  PipelineConfig c;
  c.file = m.file();
  const int version = m.Integer("format_version", 1, 1000);
  if (version != kConfigFormatVersion) {
    m.Fail("format_version", "this nfp reads version " + std::to_string(kConfigFormatVersion));
  }
  c.name = m.String("name", "");
  if (m.IsMap("grid")) {
    const io::YamlMap g = m.Map("grid");
    c.grid = GridShape{{AxisSize(g, "u"), AxisSize(g, "v"), AxisSize(g, "kappa"), AxisSize(g, "lambda")}};
    if (c.grid.samples() > (int64_t{1} << kMaxSamplesLog2)) g.Fail("", "has more than 2^28 samples");
  } else {
    if (m.String("grid") != "auto") m.Fail("grid", "must be a mapping {u, v, kappa, lambda} of powers of two, or auto");
    c.grid_auto = true;
  }
  if (m.Has("grid_max_cells")) {
    if (!c.grid_auto) m.Fail("grid_max_cells", "applies to grid: auto only");
    c.grid_max_cells = m.Integer("grid_max_cells", 1 << 8, 1 << kMaxSamplesLog2);
  }
  if (m.Has("patches")) {
    c.patches = m.Strings("patches");
    if (c.patches.empty()) m.Fail("patches", "must name at least one patch (leave it out for all)");
  }
  if (m.Has("calibrate")) {
    const io::YamlMap s = m.Map("calibrate");
    const std::string lens = s.String("lens", "auto");
    if (lens != "auto") {
      try {
        c.lens = calibration::ParseLensModel(lens);
      } catch (const Error& e) {
        s.Fail("lens", e.info().rule + ", or auto");
      }
    }
    const std::string rig = ChoiceOr(s, "rig", "auto", {"auto", "free_poses", "parametric_gantry"});
    if (rig != "auto") c.rig = calibration::ParseRigModel(rig);
    c.holdout_folds = s.Integer("holdout_folds", c.holdout_folds, 2, 100);
    c.robust_loss_scale_px = s.Number("robust_loss_scale_px", c.robust_loss_scale_px, 1e-3, 100);
    c.min_corners = s.Integer("min_corners", c.min_corners, 4, 10000);
    c.refine_corners = s.Bool("refine_corners", c.refine_corners);
  }
  if (m.Has("resample")) {
    const io::YamlMap s = m.Map("resample");
    c.method = static_cast<resample::Method>(IndexOf(kMethodNames, ChoiceOr(s, "method", "interpolate", Names(kMethodNames))));
    c.subsamples_per_axis = s.Integer("subsamples", c.subsamples_per_axis, 1, 8);
    c.spatial_subsamples_per_axis = s.Integer("spatial_subsamples", c.spatial_subsamples_per_axis, 0, 8);
    c.grazing_subsamples_per_axis = s.Integer("grazing_subsamples", c.grazing_subsamples_per_axis, 1, 8);
    c.depth_max_m = s.Number("depth_max_m", c.depth_max_m, 0, 999);
    c.depth_max_layers = s.Integer("depth_layers", c.depth_max_layers, 2, 256);
    c.depth_layer_parallax_px = s.Number("depth_layer_px", c.depth_layer_parallax_px, resample::kMinLayerParallaxPx,
                                         resample::kMaxLayerParallaxPx);
    c.depth_aperture = s.Bool("depth_aperture", c.depth_aperture);
    c.depth_sweep_cameras = s.Integer("depth_cameras", c.depth_sweep_cameras, 0, resample::kMaxDepthSweepCameras);
    if (c.depth_sweep_cameras == 1 || c.depth_sweep_cameras == 2) {
      s.Fail("depth_cameras", "must be 0 (automatic) or in [3, 8]");
    }
    c.calibration_draws = s.Integer("calibration_draws", c.calibration_draws, 0, 1000);
    c.seed = static_cast<uint64_t>(s.Integer("seed", 1, 0, std::numeric_limits<int>::max()));
  }
  if (m.Has("encode")) {
    const io::YamlMap s = m.Map("encode");
    c.budget.kind = static_cast<BudgetChoice::Kind>(IndexOf(kBudgetNames, ChoiceOr(s, "budget", "auto", Names(kBudgetNames))));
    using K = BudgetChoice::Kind;
    if (c.budget.kind == K::kAuto) {
      c.budget.auto_total_increase = s.Number("auto_total_increase", c.budget.auto_total_increase, 1e-4, 1.0);
    } else if (c.budget.kind != K::kLossless) {
      c.budget.value = s.Number("budget_value", 0, std::numeric_limits<double>::max());
      try {
        CheckBudgetValue(c.budget, "encode.budget_value", m.file());
      } catch (const Error& e) {
        s.Fail("budget_value", e.info().rule);
      }
    }
    const std::string q = ChoiceOr(s, "quantization", "auto", Names(kQuantizationNames));
    c.quantization.kind = static_cast<QuantizationChoice::Kind>(IndexOf(kQuantizationNames, q));
    if (c.quantization.kind == QuantizationChoice::Kind::kBits) c.quantization.bits = s.Integer("quantization_bits", 8, 16);
    if (c.quantization.kind == QuantizationChoice::Kind::kStep) {
      c.quantization.step = s.Number("quantization_step", 1e-30, 1e30);
    }
    if (c.quantization.kind == QuantizationChoice::Kind::kAuto) {
      c.quantization.error_share = s.Number("quantization_error_share", c.quantization.error_share, 0.01, 0.99);
    }
    const std::string colour = ChoiceOr(s, "colour", "joint", {"separate", "joint", "opponent", "joint-opponent"});
    c.colour = codec::ParseColourMode(colour);
    c.zstd_level = s.Integer("zstd_level", c.zstd_level, 1, 22);
  }
  if (m.Has("export")) {
    const io::YamlMap s = m.Map("export");
    c.export_ies = s.Bool("ies", c.export_ies);
    c.export_ldt = s.Bool("ldt", c.export_ldt);
    c.ies_version = std::stoi(ChoiceOr(s, "ies_version", "2019", {"2019", "2002"}));
    if (s.Has("angles")) {
      const std::vector<double> steps = s.Numbers("angles", 2);
      c.export_c_step_deg = steps[0];
      c.export_gamma_step_deg = steps[1];
      try {
        photometry::AngleGrid{c.export_c_step_deg, c.export_gamma_step_deg}.Validate("angles");
      } catch (const Error& e) {
        s.Fail("angles", e.info().rule);
      }
    }
    c.export_symmetry = ChoiceOr(s, "symmetry", "auto", {"auto", "none", "bilateral", "quadrilateral", "rotational"});
    c.export_tm25 = s.Bool("tm25", c.export_tm25);
    c.export_tm25_rays = s.Integer("tm25_rays", c.export_tm25_rays, 1, static_cast<int>(photometry::kMaxRays));
  }
  if (m.Has("report")) {
    const io::YamlMap s = m.Map("report");
    c.error_budget = s.Bool("error_budget", c.error_budget);
    if (s.Has("rate_distortion")) {
      c.rate_distortion = s.Numbers("rate_distortion");
      for (double r : c.rate_distortion) {
        if (!(r > 0 && r < 1)) s.Fail("rate_distortion", "every relative RMS budget must be in (0, 1)");
      }
    }
    c.held_out_positions = s.Integer("held_out_positions", c.held_out_positions, 0, 100);
    c.view_size_px = s.Integer("view_size_px", c.view_size_px, 16, 2048);
  }
  c.threads = m.Integer("threads", 0, 0, 1024);
  m.CheckAllKeysUsed();
  c.Validate();
  return c;
}

}  // namespace

const char* BudgetKindName(BudgetChoice::Kind kind) { return kBudgetNames[static_cast<size_t>(kind)]; }

BudgetChoice ParseBudgetSpec(const std::string& spec, const std::string& field) {
  BudgetChoice b;
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const int index = IndexOf(kBudgetNames, kind);
  if (index < 0) {
    throw Error({.field = field, .value = spec,
                 .rule = "must be auto, lossless, or relative_rms:F, rms:X, bytes:N, count:N"});
  }
  b.kind = static_cast<BudgetChoice::Kind>(index);
  const bool valued = b.kind != BudgetChoice::Kind::kAuto && b.kind != BudgetChoice::Kind::kLossless;
  if (valued != (colon != std::string::npos)) {
    throw Error({.field = field, .value = spec,
                 .rule = valued ? "needs a value: " + kind + ":VALUE" : kind + " takes no value"});
  }
  if (valued) {
    const std::string text = spec.substr(colon + 1);
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, b.value);
    if (ec != std::errc() || ptr != end) throw Error({.field = field, .value = spec, .rule = "the value is not a number"});
    CheckBudgetValue(b, field, "");
  }
  return b;
}

nlohmann::json PipelineConfig::SectionJson(const std::string& stage) const {
  using nlohmann::json;
  if (stage == "calibrate") {
    return {{"lens", lens ? calibration::LensModelName(*lens) : "auto"},
            {"rig", rig ? calibration::RigModelName(*rig) : "auto"},
            {"holdout_folds", holdout_folds},
            {"robust_loss_scale_px", robust_loss_scale_px},
            {"min_corners", min_corners},
            {"refine_corners", refine_corners}};
  }
  if (stage == "resample") {
    return {{"grid", {grid.nu(), grid.nv(), grid.nk(), grid.nl()}},
            {"grid_auto", grid_auto},
            {"grid_max_cells", grid_max_cells},
            {"patches", patches},
            {"method", kMethodNames[static_cast<size_t>(method)]},
            {"subsamples", subsamples_per_axis},
            {"spatial_subsamples", spatial_subsamples_per_axis},
            {"grazing_subsamples", grazing_subsamples_per_axis},
            {"depth_max_m", depth_max_m},
            {"depth_layers", depth_max_layers},
            {"depth_layer_px", depth_layer_parallax_px},
            {"depth_aperture", depth_aperture},
            {"depth_cameras", depth_sweep_cameras},
            {"calibration_draws", calibration_draws},
            {"seed", seed}};
  }
  if (stage == "encode") {
    json j = {{"budget", BudgetKindName(budget.kind)},
              {"quantization", kQuantizationNames[static_cast<size_t>(quantization.kind)]},
              {"colour", codec::ColourModeName(colour)},
              {"zstd_level", zstd_level}};
    if (budget.kind == BudgetChoice::Kind::kAuto) {
      j["auto_total_increase"] = budget.auto_total_increase;
    } else if (budget.kind != BudgetChoice::Kind::kLossless) {
      j["budget_value"] = budget.value;
    }
    if (quantization.kind == QuantizationChoice::Kind::kBits) j["quantization_bits"] = quantization.bits;
    if (quantization.kind == QuantizationChoice::Kind::kStep) j["quantization_step"] = quantization.step;
    if (quantization.kind == QuantizationChoice::Kind::kAuto) j["quantization_error_share"] = quantization.error_share;
    return j;
  }
  if (stage == "export") {
    return {{"ies", export_ies},
            {"ldt", export_ldt},
            {"ies_version", ies_version},
            {"angles", {export_c_step_deg, export_gamma_step_deg}},
            {"symmetry", export_symmetry},
            {"tm25", export_tm25},
            {"tm25_rays", export_tm25_rays}};
  }
  if (stage == "report") {
    return {{"error_budget", error_budget},
            {"rate_distortion", rate_distortion},
            {"held_out_positions", held_out_positions},
            {"view_size_px", view_size_px}};
  }
  NFP_CHECK(false && "unknown stage");
  return {};
}

nlohmann::json PipelineConfig::ToJson() const {
  return {{"file", file}, {"name", name},
          {"calibrate", SectionJson("calibrate")}, {"resample", SectionJson("resample")},
          {"encode", SectionJson("encode")}, {"export", SectionJson("export")}, {"report", SectionJson("report")},
          {"threads", threads}};
}

void PipelineConfig::Validate() const {
  // The stages validate their own options again when they run; these are
  // the checks a configuration built in code (not read from YAML) needs.
  ValidateGridShape(grid, "grid");
  if (subsamples_per_axis < 1) throw Error({.file = file, .field = "resample.subsamples", .rule = "must be at least 1"});
  if (calibration_draws < 0) throw Error({.file = file, .field = "resample.calibration_draws", .rule = "must be >= 0"});
  CheckBudgetValue(budget, "encode.budget_value", file);
}

calibration::DetectOptions PipelineConfig::MakeDetectOptions() const {
  calibration::DetectOptions o;
  o.min_corners = min_corners;
  o.refine_corners = refine_corners;
  o.threads = threads;
  return o;
}

calibration::CalibrateOptions PipelineConfig::MakeCalibrateOptions() const {
  calibration::CalibrateOptions o;
  o.lens = lens;
  o.rig = rig;
  o.holdout_folds = holdout_folds;
  o.robust_loss_scale_px = robust_loss_scale_px;
  o.threads = threads;
  return o;
}

resample::ResampleOptions PipelineConfig::MakeResampleOptions() const {
  resample::ResampleOptions o;
  o.method = method;
  o.grid = grid;
  o.subsamples_per_axis = subsamples_per_axis;
  o.spatial_subsamples_per_axis = spatial_subsamples_per_axis;
  o.grazing_subsamples_per_axis = grazing_subsamples_per_axis;
  o.depth_max_m = depth_max_m;
  o.depth_max_layers = depth_max_layers;
  o.depth_layer_parallax_px = depth_layer_parallax_px;
  o.depth_aperture = depth_aperture;
  o.depth_sweep_cameras = depth_sweep_cameras;
  o.calibration_draws = calibration_draws;
  o.seed = seed;
  o.threads = threads;
  return o;
}

PipelineConfig LoadPipelineConfig(const fs::path& path) { return FromYaml(io::YamlMap::LoadFile(path)); }

PipelineConfig ParsePipelineConfig(const std::string& text, const std::string& name) {
  return FromYaml(io::YamlMap::LoadString(text, name));
}

fs::path FindConfigFile(const std::string& name_or_path, const fs::path& source_configs_dir) {
  const fs::path path(name_or_path);
  if (name_or_path.ends_with(".yaml") || name_or_path.find('/') != std::string::npos) {
    if (fs::exists(path) || path.is_absolute()) return path;
    // configs/fast.yaml from outside the source tree
    if (path.begin() != path.end() && *path.begin() == "configs" && fs::exists(source_configs_dir.parent_path() / path)) {
      return source_configs_dir.parent_path() / path;
    }
    return path;
  }
  for (const fs::path& dir : {fs::path("configs"), source_configs_dir}) {
    if (fs::exists(dir / (name_or_path + ".yaml"))) return dir / (name_or_path + ".yaml");
  }
  throw Error({.field = "--config", .value = name_or_path,
               .rule = "no such configuration: give a .yaml path or one of fast, balanced, accurate (configs/)"});
}

}  // namespace nfp::pipeline
