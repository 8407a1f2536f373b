#include "nfp/pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>
#include <sstream>
#include <tuple>
#include <utility>

#include "nfp/acquisition/poses_yaml.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/format.h"
#include "nfp/io/npy.h"
#include "nfp/pipeline/error_budget.h"
#include "nfp/pipeline/report.h"
#include "nfp/pipeline/stage_cache.h"
#include "pipeline/encode_options.h"
#include "pipeline/far_field.h"
#include "pipeline/held_out.h"
#include "pipeline/report_build.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
json FiniteOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

class Log {
 public:
  explicit Log(std::function<void(const std::string&)> console) : console_(std::move(console)) {}
  void operator()(const std::string& line) {
    const std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    text_ += std::string(stamp) + "  " + line + "\n";
    if (console_) console_(line);
  }
  const std::string& text() const { return text_; }

 private:
  std::function<void(const std::string&)> console_;
  std::string text_;
};

// Patch names become file names: keep them to a safe alphabet.
void CheckPatchName(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 64 &&
                  name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") ==
                      std::string::npos;
  if (!ok) {
    throw Error({.file = "capture.yaml", .field = "patches.name", .value = name,
                 .rule = "a patch name used in output file names must be 1 to 64 of [A-Za-z0-9_-]"});
  }
}

LightField CoverageField(const GridShape& grid, const std::vector<uint8_t>& coverage) {
  NFP_CHECK_EQ(static_cast<int64_t>(coverage.size()), grid.samples());
  LightField f(grid, 1);
  for (size_t i = 0; i < coverage.size(); ++i) f.data()[i] = coverage[i] ? 1.0f : 0.0f;
  return f;
}

std::vector<uint8_t> CoverageFromField(const LightField& f) {
  std::vector<uint8_t> out(f.data().size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = f.data()[i] > 0.5f;
  return out;
}

using internal::BuildReport;
using internal::BuiltReport;
using internal::PatchData;

// Sequences the stages, reuses what the cache allows and swaps the output
// directory into place (docs/pipeline.md, "Stages and outputs").
class Runner {
 public:
  Runner(const fs::path& capture_dir, const PipelineConfig& config, const fs::path& out_dir,
         const ProcessOptions& options)
      : config_(config), options_(options), log_(options.console), manifest_(acquisition::ReadCaptureManifest(capture_dir)),
        ws_(out_dir) {
    if (options.budget) config_.budget = *options.budget;
    NFP_CHECK(options_.stages.calibrate && options_.stages.resample);
    const std::vector<std::string> names = config_.patches;
    if (names.empty()) {
      for (const Patch& p : manifest_.patches) patches_.push_back({.patch = p});
    } else {
      for (const std::string& n : names) patches_.push_back({.patch = manifest_.FindPatch(n)});
    }
    for (const PatchData& p : patches_) CheckPatchName(p.patch.name);
    has_truth_ = fs::is_regular_file(manifest_.directory / "truth" / "camera_poses.yaml");
    if (has_truth_) truth_poses_ = acquisition::ReadCameraPosesYaml(manifest_.directory / "truth" / "camera_poses.yaml");
  }

  ProcessResult Run() {
    const Clock::time_point start = Clock::now();
    log_("process " + manifest_.directory.string() + " -> " + ws_.out_dir().string() + " (config " +
         (config_.name.empty() ? config_.file : config_.name) + ")");
    Calibrate();
    Resample();
    Encode();
    if (has_truth_ && config_.error_budget) Reference();
    Report();
    log_("done in " + Fixed(SecondsSince(start), 1) + " s");
    WriteFileAtomic(ws_.dir() / "log.txt", log_.text());
    ws_.Commit();
    result_.out_dir = ws_.out_dir();
    return result_;
  }

 private:
  void Progress(const std::string& label, int64_t done, int64_t total) {
    if (options_.progress) options_.progress(label, done, total);
  }

  // Starts a stage: reused (true) or to run (false, old outputs forgotten).
  bool Begin(const std::string& stage, const StageKey& key, json* summary) {
    if (std::optional<json> record = ws_.Reusable(stage, key)) {
      *summary = record->value("summary", json::object());
      log_("stage " + stage + ": reused (key " + key.hex() + ")");
      result_.stages.push_back({stage, true, 0.0, key.hex()});
      return true;
    }
    ws_.Forget(stage);
    log_("stage " + stage + ": running (key " + key.hex() + ")");
    return false;
  }

  void End(const std::string& stage, const StageKey& key, const std::vector<std::string>& outputs,
           Clock::time_point start, const json& summary) {
    const double seconds = SecondsSince(start);
    ws_.Record(stage, key, outputs, seconds, summary);
    log_("stage " + stage + ": done in " + Fixed(seconds, 2) + " s");
    result_.stages.push_back({stage, false, seconds, key.hex()});
  }

  void AddLuminanceFrames(StageKey& key) const {
    for (const acquisition::CapturePosition& p : manifest_.positions) {
      for (const acquisition::CaptureFrame& f : p.luminance) key.AddFile(f.file, f.path);
    }
    // The photometric calibration's frames change every luminance value.
    const acquisition::PhotometricCalibrationFrames& ph = manifest_.photometric;
    for (const acquisition::CaptureFrame& f : ph.darks) key.AddFile(f.file, f.path);
    if (ph.flat) key.AddFile(ph.flat->frame.file, ph.flat->frame.path);
    if (ph.reference) key.AddFile(ph.reference->frame.file, ph.reference->frame.path);
  }

  void Calibrate() {
    StageKey key("calibrate");
    key.Add("version", kPipelineVersion);
    key.AddJson("config", config_.SectionJson("calibrate"));
    key.AddFile("capture.yaml", manifest_.directory / "capture.yaml");
    for (const acquisition::CaptureFrame& f : manifest_.intrinsics) key.AddFile(f.file, f.path);
    for (const acquisition::CapturePosition& p : manifest_.positions) key.AddFile(p.target.file, p.target.path);
    calibrate_key_ = key.hex();
    if (Begin("calibrate", key, &calibrate_summary_)) {
      calibration_ = calibration::ReadCalibrationYaml(ws_.dir() / "calibration.yaml");
      return;
    }
    const Clock::time_point start = Clock::now();
    calibration::CalibrateSummary summary;
    calibration_ = options_.stages.calibrate(
        manifest_, config_.MakeDetectOptions(), config_.MakeCalibrateOptions(), &summary,
        [this](const std::string& stage, int done, int total) { Progress("calibrate: " + stage, done, total); });
    if (!summary.usable) {
      throw Error({.file = (manifest_.directory / "capture.yaml").string(), .section = "calibrate",
                   .rule = "the calibration is not usable: " + summary.message});
    }
    calibrate_summary_ = {{"usable", summary.usable}, {"message", summary.message}, {"seconds", summary.seconds},
                          {"views_used", summary.views_used}, {"views_dropped", summary.views_dropped}};
    if (summary.opencv_default.differs) {
      const calibration::OpenCvDefaultComparison& o = summary.opencv_default;
      calibrate_summary_["opencv_default"] = {
          {"text", o.text},
          {"intrinsics", {{"fx", o.opencv_default.fx}, {"fy", o.opencv_default.fy}, {"cx", o.opencv_default.cx},
                          {"cy", o.opencv_default.cy}}},
          {"fx_change_px", o.fx_change_px}, {"cx_change_px", o.cx_change_px}, {"cy_change_px", o.cy_change_px},
          // In the chosen calibration's standard errors; null without a covariance.
          {"fx_change_sigmas", FiniteOrNull(o.fx_change_sigmas)}, {"cx_change_sigmas", FiniteOrNull(o.cx_change_sigmas)},
          {"cy_change_sigmas", FiniteOrNull(o.cy_change_sigmas)}};
    }
    calibration::WriteCalibrationYaml(ws_.dir() / "calibration.yaml", calibration_);
    log_("  " + calibration::LensModelName(calibration_.lens_model) + " lens, " +
         calibration::RigModelName(calibration_.rig_model) + ", residual RMS " +
         Fixed(calibration_.residual_rms_px, 3) + " px, " + std::to_string(summary.views_used) + " views used, " +
         std::to_string(summary.views_dropped) + " dropped" + (summary.message.empty() ? "" : ": " + summary.message));
    if (summary.opencv_default.differs) log_("  vs OpenCV: " + summary.opencv_default.text);
    End("calibrate", key, {"calibration.yaml"}, start, calibrate_summary_);
  }

  resample::ResampleOptions ResampleOptionsFor(const calibration::Calibration& c) const {
    resample::ResampleOptions o = config_.MakeResampleOptions();
    if (!c.has_covariance()) o.calibration_draws = 0;  // a calibration taken as given has no spread
    return o;
  }

  // grid: auto: the finest grid every patch supports, capped.
  void ResolveAutoGrid() {
    if (!config_.grid_auto) return;
    GridShape grid{{1 << kMaxAxisLog2, 1 << kMaxAxisLog2, 1 << kMaxAxisLog2, 1 << kMaxAxisLog2}};
    for (const PatchData& p : patches_) {
      const resample::GridSupport s = SupportFor(p.patch);
      const GridShape capped = resample::CapGrid(s.finest, config_.grid_max_cells, p.patch);
      for (size_t a = 0; a < grid.size.size(); ++a) grid.size[a] = std::min(grid.size[a], capped.size[a]);
      log_("  " + p.patch.name + ": the capture supports " + s.finest.ToString() + " (" + GridSupportWords(s) + ")");
    }
    config_.grid = grid;
    log_("  grid: auto chose " + grid.ToString() + " (at most " + std::to_string(config_.grid_max_cells) + " cells)");
  }

  resample::GridSupport SupportFor(const Patch& patch) const {
    return resample::SupportedGrid(resample::MeasureCaptureSampling(calibration_, patch), patch);
  }

  void Resample() {
    ResolveAutoGrid();
    StageKey key("resample");
    key.Add("version", kPipelineVersion);
    key.Add("calibrate", calibrate_key_);
    key.AddJson("config", config_.SectionJson("resample"));
    AddLuminanceFrames(key);
    resample_key_ = key.hex();
    json summary;
    if (Begin("resample", key, &summary)) {
      for (PatchData& p : patches_) {
        const std::string& n = p.patch.name;
        p.resampled.radiance = io::ReadLightFieldNpy(ws_.dir() / ("lightfield_" + n + ".npy"));
        p.resampled.noise_variance = io::ReadLightFieldNpy(ws_.dir() / ("noise_variance_" + n + ".npy"));
        p.resampled.calibration_variance = io::ReadLightFieldNpy(ws_.dir() / ("calibration_variance_" + n + ".npy"));
        p.resampled.coverage = CoverageFromField(io::ReadLightFieldNpy(ws_.dir() / ("coverage_" + n + ".npy")));
        p.resample_summary = summary.value(n, json::object());
      }
      return;
    }
    const Clock::time_point start = Clock::now();
    const resample::ResampleOptions options = ResampleOptionsFor(calibration_);
    if (options.calibration_draws != config_.calibration_draws) {
      log_("  the calibration has no covariance: no calibration draws");
    }
    std::vector<std::string> outputs;
    for (PatchData& p : patches_) {
      const std::string& n = p.patch.name;
      p.resampled = options_.stages.resample(manifest_, calibration_, p.patch, options,
                                             [this, &n](const std::string& stage, int64_t done, int64_t total) {
                                               Progress("resample " + n + ": " + stage, done, total);
                                             });
      const resample::ResampleSummary& s = p.resampled.summary;
      p.resample_summary = {{"seconds", s.seconds}, {"read_seconds", s.read_seconds}, {"cells", s.cells},
                            {"covered_cells", s.covered_cells}, {"uncovered_cells", s.uncovered_cells},
                            {"positions_used", s.positions_used}, {"calibration_draws", options.calibration_draws},
                            {"method", resample::MethodName(options.method)}};
      if (s.depth_layers > 0) p.resample_summary["depth"] = DepthSummaryJson(s);
      const resample::GridSupport support = SupportFor(p.patch);
      p.resample_summary["grid_support"] = GridSupportJson(support, options.grid);
      summary[n] = p.resample_summary;
      io::WriteLightFieldNpy(ws_.dir() / ("lightfield_" + n + ".npy"), p.resampled.radiance);
      io::WriteLightFieldNpy(ws_.dir() / ("noise_variance_" + n + ".npy"), p.resampled.noise_variance);
      io::WriteLightFieldNpy(ws_.dir() / ("calibration_variance_" + n + ".npy"), p.resampled.calibration_variance);
      io::WriteLightFieldNpy(ws_.dir() / ("coverage_" + n + ".npy"),
                             CoverageField(p.resampled.radiance.shape(), p.resampled.coverage));
      for (const char* prefix : {"lightfield_", "noise_variance_", "calibration_variance_", "coverage_"}) {
        outputs.push_back(prefix + n + ".npy");
      }
      log_("  " + n + ": " + p.resampled.radiance.shape().ToString() + ", " + std::to_string(s.covered_cells) +
           " cells covered, " + std::to_string(s.uncovered_cells) + " unseen, " + std::to_string(s.positions_used) +
           " positions, " + Fixed(s.seconds, 2) + " s");
      if (s.depth_layers > 0) {
        log_("  " + n + ": depth sweep " + std::to_string(s.depth_layers) + " layers to " + Fixed(s.depth_max_m, 3) +
             " m (" + (s.depth_range_from_data ? "range from the images" : "range configured") + "), median depth " +
             Fixed(s.depth_median_m, 3) + " m, " + Percent(s.depth_at_patch_plane) + " at the patch plane, " +
             Percent(s.depth_at_deepest) + " at the deepest layer");
      }
      const std::string finer = resample::FinerThanSupported(options.grid, support);
      log_("  " + n + ": the capture supports " + support.finest.ToString() + " (" + GridSupportWords(support) + ")" +
           (finer.empty() ? "" : "; the grid is finer than that (" + finer + "): its extra cells are interpolated"));
    }
    End("resample", key, outputs, start, summary);
  }

  double MeasurementRms(const PatchData& p) const {
    return Quadrature({RmsOfVariance(p.resampled.noise_variance), RmsOfVariance(p.resampled.calibration_variance)});
  }

  void Encode() {
    StageKey key("encode");
    key.Add("version", kPipelineVersion);
    key.Add("resample", resample_key_);
    json section = config_.SectionJson("encode");
    if (options_.budget) {  // the command line's budget replaces the file's
      section["budget"] = BudgetKindName(config_.budget.kind);
      section["budget_value"] = config_.budget.value;
    }
    key.AddJson("config", section);
    key.AddJson("export", config_.SectionJson("export"));
    // auto sizes compression against the whole predicted error, whose
    // sampling part comes from the held-out positions.
    const bool auto_budget = config_.budget.kind == BudgetChoice::Kind::kAuto;
    if (auto_budget) key.Add("held_out_positions", std::to_string(config_.held_out_positions));
    encode_key_ = key.hex();
    json summary;
    if (Begin("encode", key, &summary)) {
      for (PatchData& p : patches_) {
        p.compressed = codec::ReadWlf(ws_.dir() / (p.patch.name + ".wlf"));
        p.encode = summary.value(p.patch.name, json::object());
      }
      photometry_ = summary.value("photometry", json(nullptr));
      return;
    }
    const Clock::time_point start = Clock::now();
    std::vector<std::string> outputs;
    for (PatchData& p : patches_) {
      const Clock::time_point t = Clock::now();
      json chosen;
      const double sampling = auto_budget ? SamplingRms(p) : 0.0;
      const codec::EncodeOptions o =
          internal::EncodeOptionsFor(config_, config_.budget, p.patch, MeasurementRms(p), sampling, &chosen);
      p.compressed = codec::CompressedLightField::Encode(p.resampled.radiance, o);
      const std::string file = p.patch.name + ".wlf";
      const uint64_t file_bytes = codec::WriteWlf(ws_.dir() / file, p.compressed, o.zstd_level);
      p.encode = {{"file", file}, {"budget", chosen}, {"stats", internal::StatsJson(p.compressed.stats(), file_bytes)},
                  {"seconds", SecondsSince(t)}};
      summary[p.patch.name] = p.encode;
      outputs.push_back(file);
      const codec::EncodeStats& s = p.compressed.stats();
      log_("  " + file + ": " + std::to_string(file_bytes) + " bytes, " + std::to_string(s.kept_coefficients) +
           " of " + std::to_string(s.coefficients) + " coefficients, equation-5 relative RMS " +
           Percent(s.predicted_relative_rms));
    }
    photometry_ = internal::ExportFarField({.config = config_,
                                            .patches = patches_,
                                            .dir = ws_.dir(),
                                            .simulated = has_truth_,
                                            .log = [this](const std::string& line) { log_(line); }},
                                           &outputs);
    if (!photometry_.is_null()) summary["photometry"] = photometry_;
    End("encode", key, outputs, start, summary);
  }

  calibration::Calibration TrueCalibration() const {
    return calibration::KnownCalibration(truth_poses_.true_camera, truth_poses_.true_camera_from_luminaire,
                                         truth_poses_.angles);
  }

  calibration::Calibration NominalCalibration() const {
    std::vector<acquisition::Pose> poses;
    std::vector<acquisition::GantryAngles> angles;
    for (size_t i = 0; i < manifest_.positions.size(); ++i) {
      poses.push_back(manifest_.NominalCameraFromLuminaire(i));
      angles.push_back(manifest_.positions[i].nominal_angles);
    }
    return calibration::KnownCalibration(manifest_.nominal_camera, poses, angles);
  }

  void Reference() {
    StageKey key("reference");
    key.Add("version", kPipelineVersion);
    key.AddJson("config", config_.SectionJson("resample"));
    key.AddFile("capture.yaml", manifest_.directory / "capture.yaml");
    key.AddFile("truth/camera_poses.yaml", manifest_.directory / "truth" / "camera_poses.yaml");
    AddLuminanceFrames(key);
    reference_key_ = key.hex();
    json summary;
    auto file = [](const std::string& n, const char* which) {
      return "reference/lightfield_" + n + "_" + which + "_calibration.npy";
    };
    if (Begin("reference", key, &summary)) {
      for (PatchData& p : patches_) {
        p.true_calibration = io::ReadLightFieldNpy(ws_.dir() / file(p.patch.name, "true"));
        p.nominal_calibration = io::ReadLightFieldNpy(ws_.dir() / file(p.patch.name, "nominal"));
      }
      return;
    }
    const Clock::time_point start = Clock::now();
    fs::create_directories(ws_.dir() / "reference");
    const calibration::Calibration truth = TrueCalibration(), nominal = NominalCalibration();
    std::vector<std::string> outputs;
    for (PatchData& p : patches_) {
      const std::string& n = p.patch.name;
      for (const auto& [which, cal, field] :
           {std::tuple{"true", &truth, &p.true_calibration}, std::tuple{"nominal", &nominal, &p.nominal_calibration}}) {
        // which = which: clang 14 (the fuzz build) cannot capture a structured binding.
        *field = options_.stages
                     .resample(manifest_, *cal, p.patch, ResampleOptionsFor(*cal),
                               [this, &n, which = which](const std::string& stage, int64_t done, int64_t total) {
                                 Progress(std::string("reference ") + n + " (" + which + "): " + stage, done, total);
                               })
                     .radiance;
        io::WriteLightFieldNpy(ws_.dir() / file(n, which), *field);
        outputs.push_back(file(n, which));
      }
    }
    End("reference", key, outputs, start, {{"patches", patches_.size()}});
  }

  // Everything the report shows, computed from the stages' outputs.
  void Report() {
    StageKey key("report");
    key.Add("version", kPipelineVersion);
    key.Add("calibrate", calibrate_key_);
    key.Add("resample", resample_key_);
    key.Add("encode", encode_key_);
    key.Add("reference", reference_key_);
    key.AddJson("config", config_.SectionJson("report"));
    key.Add("error_budget", has_truth_ && config_.error_budget ? "truth" : "predicted");
    if (has_truth_ && config_.error_budget) {
      for (const PatchData& p : patches_) {
        key.AddFile("truth/lightfield_" + p.patch.name + ".npy", TruthFile(p));
        if (fs::exists(TruthNoiseFile(p))) {
          key.AddFile("truth/lightfield_" + p.patch.name + "_noise_variance.npy", TruthNoiseFile(p));
        }
      }
    }
    json summary;
    // report.json is rewritten every run and not among the hashed outputs:
    // without it the stage cannot be reused.
    if (!fs::exists(ws_.dir() / "report.json")) ws_.Forget("report");
    const bool reused = Begin("report", key, &summary);
    const Clock::time_point start = Clock::now();
    if (reused) {
      report_ = json::parse(ReadFile(ws_.dir() / "report.json", 64 << 20));
    } else {
      BuiltReport built = BuildReport({.manifest = manifest_,
                                       .config = config_,
                                       .calibration = calibration_,
                                       .calibrate_summary = calibrate_summary_,
                                       .truth = has_truth_ ? &truth_poses_ : nullptr,
                                       .patches = patches_,
                                       .photometry = photometry_,
                                       .held_out = [this]() -> const internal::HeldOutResult& { return HeldOut(); },
                                       .log = [this](const std::string& line) { log_(line); },
                                       .dir = ws_.dir()});
      report_ = std::move(built.report);
      figures_ = std::move(built.figures);
    }
    // The stage list covers this run, so it is refreshed even when reused.
    json stages = json::array();
    for (const StageOutcome& s : result_.stages) {
      stages.push_back({{"name", s.name}, {"reused", s.reused}, {"seconds", s.seconds}, {"key", s.key}});
    }
    stages.push_back({{"name", "report"}, {"reused", reused}, {"seconds", SecondsSince(start)}, {"key", key.hex()}});
    report_["stages"] = stages;
    WriteFileAtomic(ws_.dir() / "report.json", report_.dump(2) + "\n");
    if (reused) {
      result_.stages.push_back({"report", true, 0.0, key.hex()});
    } else {
      WriteReportHtml(ws_.dir() / "report.html", report_, figures_);
      std::vector<std::string> outputs = {"report.html"};
      for (const Figure& f : figures_) outputs.push_back("figures/" + f.file_name());
      // report.json is rewritten on every run (the stage list), so it is not
      // among the hashed outputs.
      End("report", key, outputs, start, {{"figures", figures_.size()}});
    }
    result_.report = report_;
  }

  fs::path TruthFile(const PatchData& p) const { return internal::TruthFile(manifest_.directory, p.patch.name); }
  fs::path TruthNoiseFile(const PatchData& p) const {
    return internal::TruthNoiseFile(manifest_.directory, p.patch.name);
  }

  // The held-out check, computed once per run: by the encode stage where
  // `--budget auto` needs its sampling part, else by the report.
  const internal::HeldOutResult& HeldOut() {
    if (!held_out_) {
      internal::HeldOutInputs in{
          .manifest = manifest_,
          .calibration = calibration_,
          .patches = {},
          .config = config_,
          .resample = options_.stages.resample,
          .encode_options = [this](const Patch& patch, double m, json* chosen) {
            return internal::EncodeOptionsFor(config_, config_.budget, patch, m, 0, chosen);
          },
          .log = [this](const std::string& line) { log_(line); },
          .progress = options_.progress};
      for (const PatchData& p : patches_) in.patches.push_back({p.patch, p.resampled});
      held_out_ = internal::RunHeldOutCheck(in, ws_.dir() / ".figures-work");
    }
    return *held_out_;
  }

  // The predicted sampling error of patch p in units of L (0 when the
  // held-out check did not measure it).
  double SamplingRms(const PatchData& p) {
    const json& h = HeldOut().report["patches"];
    const std::string& n = p.patch.name;
    if (!h.contains(n) || !h[n]["sampling_relative_rms"].is_number()) return 0;
    return h[n]["sampling_relative_rms"].get<double>() * p.resampled.radiance.Rms();
  }

  std::optional<internal::HeldOutResult> held_out_;  // HeldOut()'s, once per run
  json photometry_;                                  // the far-field export's summary (null: none asked for)
  PipelineConfig config_;
  ProcessOptions options_;
  Log log_;
  acquisition::CaptureManifest manifest_;
  Workspace ws_;
  std::vector<PatchData> patches_;
  bool has_truth_ = false;
  acquisition::CameraPosesRecord truth_poses_;
  calibration::Calibration calibration_;
  json calibrate_summary_ = json::object();
  std::string calibrate_key_, resample_key_, encode_key_, reference_key_;
  json report_;
  std::vector<Figure> figures_;
  ProcessResult result_;
};

}  // namespace

ProcessResult Process(const fs::path& capture_dir, const PipelineConfig& config, const fs::path& out_dir,
                      const ProcessOptions& options) {
  Runner runner(capture_dir, config, out_dir, options);
  return runner.Run();
}

std::string FormatSummary(const ProcessResult& r) {
  std::ostringstream s;
  const json& j = r.report;
  s << "nfp process: " << r.out_dir.string() << "\n  stages  ";
  for (const StageOutcome& st : r.stages) {
    s << st.name << (st.reused ? " (reused)" : " (" + Fixed(st.seconds, 1) + " s)") << "  ";
  }
  const json& cal = j.value("calibration", json::object());
  s << "\n  calibration  " << cal.value("lens_model", "") << " lens, " << cal.value("rig_model", "")
    << ", residual RMS "
    << (cal.contains("residual_rms_px") && cal["residual_rms_px"].is_number() ? Fixed(cal["residual_rms_px"].get<double>(), 3) : "-")
    << " px, " << cal.value("views_used", 0) << " views used, " << cal.value("views_dropped", 0) << " dropped\n";
  for (const json& p : j.value("patches", json::array())) {
    const json& stats = p["encode"].value("stats", json::object());
    s << "  patch " << p.value("name", "") << "  " << p.value("grid", "") << ", " << p["encode"].value("file", "")
      << " " << stats.value("file_bytes", 0) << " bytes (" << stats.value("kept_coefficients", 0) << " of "
      << stats.value("coefficients", 0) << " coefficients)\n";
    const json& rs = p.value("resample", json::object());
    if (rs.contains("depth") && rs["depth"].is_object()) {
      const json& d = rs["depth"];
      s << "    resampling  depth-aware: " << d.value("layers", 0) << " layers to " << Fixed(d.value("max_m", 0.0), 3)
        << " m (" << (d.value("range_from_data", false) ? "range from the images" : "range configured")
        << "), median depth " << Fixed(d.value("median_m", 0.0), 3) << " m, " << Percent(d.value("at_patch_plane", 0.0))
        << " at the patch plane\n";
    }
    const json& b = p["budget"];
    if (b["truth"].is_object()) {
      const json& t = b["truth"];
      s << "    error (relative RMS vs truth, whose own noise is "
        << (t["truth_noise_relative_rms"].is_number() ? Percent(t["truth_noise_relative_rms"]) : std::string("unknown"))
        << "): resampling " << Percent(t["resample_true_calibration"]) << " true cal, "
        << Percent(t["resample_estimated_calibration"]) << " estimated, " << Percent(t["resample_nominal_calibration"])
        << " nominal\n    compression " << Percent(t["compression_equation5"]) << " (equation 5), "
        << Percent(t["compression_measured"]) << " measured;  total " << Percent(t["total_measured"]) << " measured, "
        << Percent(t["total_predicted"]) << " predicted\n";
    } else {
      const json& t = b["predicted"];
      s << "    error (predicted, relative RMS): noise " << Percent(t["noise"]) << ", calibration " << Percent(t["calibration"])
        << ", sampling " << (t["sampling"].is_number() ? Percent(t["sampling"]) : std::string("not measured"))
        << ", compression " << Percent(t["compression_equation5"]) << ";  total " << Percent(t["total"]) << "\n";
    }
    const json& f = p["flux"];
    s << "    flux " << Fixed(f["compressed_lm"].get<double>(), 2) << " lm from the .wlf";
    if (f["truth_lm"].is_number()) {
      s << ", true " << Fixed(f["truth_lm"].get<double>(), 2) << " lm ("
        << Fixed(100 * f["relative_difference"].get<double>(), 2) << " %)";
    }
    s << "\n";
  }
  if (r.report.contains("photometry")) {
    const json& ph = r.report["photometry"];
    s << "  far field  " << ph["symmetry"].get<std::string>() << " symmetry, " << Fixed(ph["table_flux_lm"].get<double>(), 1)
      << " lm in the table (" << Fixed(ph["wlf_flux_lm"].get<double>(), 1) << " in the .wlf), peak "
      << Fixed(ph["max_candela"].get<double>(), 1) << " cd:";
    for (const json& f : ph["files"]) s << " " << (r.out_dir / f.get<std::string>()).string();
    s << "\n";
  }
  s << "  report  " << (r.out_dir / "report.html").string() << ", " << (r.out_dir / "report.json").string() << "\n";
  return s.str();
}

json GridSupportJson(const resample::GridSupport& support, const GridShape& used) {
  const GridShape& f = support.finest;
  const std::string finer = resample::FinerThanSupported(used, support);
  return {{"finest", {f.nu(), f.nv(), f.nk(), f.nl()}},
          {"used", {used.nu(), used.nv(), used.nk(), used.nl()}},
          {"finer_than_supported", finer.empty() ? json(nullptr) : json(finer)},
          {"cameras", support.sampling.cameras},
          {"camera_spacing_deg", support.sampling.camera_spacing_rad * 180.0 / M_PI},
          {"pixel_footprint_mm", 1000.0 * support.sampling.pixel_footprint_m},
          {"pixel_rays", support.sampling.rays}};
}

std::string GridSupportWords(const resample::GridSupport& s) {
  char text[160];
  std::snprintf(text, sizeof text, "%.3g pixel rays from %d cameras %.1f deg apart, pixels %.2f mm on the patch",
                s.sampling.rays, s.sampling.cameras, s.sampling.camera_spacing_rad * 180.0 / M_PI,
                1000.0 * s.sampling.pixel_footprint_m);
  return text;
}

json DepthSummaryJson(const resample::ResampleSummary& s) {
  if (s.depth_layers == 0) return nullptr;
  return {{"layers", s.depth_layers},
          {"max_m", s.depth_max_m},
          {"step_m", s.depth_step_m},
          {"range_from_data", s.depth_range_from_data},
          {"aperture", s.depth_aperture},
          {"median_m", s.depth_median_m},
          {"at_patch_plane", s.depth_at_patch_plane},
          {"at_deepest", s.depth_at_deepest},
          {"undecided", s.depth_undecided},
          {"sweep_cameras", s.depth_sweep_cameras},
          {"camera_spacing_deg", s.camera_spacing_deg}};
}

}  // namespace nfp::pipeline
