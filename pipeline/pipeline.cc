#include "nfp/pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <optional>
#include <sstream>
#include <utility>

#include "nfp/acquisition/poses_yaml.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/format.h"
#include "nfp/pipeline/report.h"
#include "nfp/pipeline/stage_cache.h"
#include "pipeline/calibrate_stage.h"
#include "pipeline/encode_options.h"
#include "pipeline/encode_stage.h"
#include "pipeline/held_out.h"
#include "pipeline/reference_stage.h"
#include "pipeline/report_build.h"
#include "pipeline/resample_stage.h"
#include "pipeline/stage_env.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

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

using internal::BuildReport;
using internal::BuiltReport;
using internal::PatchData;
using internal::StageRun;

// Sequences the stages, reuses what the cache allows and swaps the output
// directory into place (docs/pipeline.md, "Stages and outputs"). The stages'
// work lives in their units (calibrate_stage.h, resample_stage.h,
// encode_stage.h, reference_stage.h, report_build.h): each gives a key, a
// run and a load; the runner decides which of the last two a key allows.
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
    const internal::StageEnv env = Env();
    const StageKey calibrate = internal::CalibrateStageKey(manifest_, config_);
    RunOrLoad(
        "calibrate", calibrate,
        [&](const json& summary) {
          std::optional<internal::CalibrateStageOutput> loaded = internal::LoadCalibrateStage(env, summary);
          if (loaded) Take(std::move(*loaded));
          return loaded.has_value();
        },
        [&](StageRun* run) { Take(internal::RunCalibrateStage(env, options_.stages.calibrate, run)); });

    if (config_.grid_auto) config_.grid = internal::AutoGrid(env, calibration_, patches_);
    const StageKey resample = internal::ResampleStageKey(manifest_, config_, calibrate.hex());
    RunOrLoad(
        "resample", resample,
        [&](const json& summary) {
          internal::LoadResampleStage(env, summary, &patches_);
          return true;
        },
        [&](StageRun* run) {
          internal::RunResampleStage(env, options_.stages.resample, calibration_, &patches_, run);
        });

    const StageKey encode = internal::EncodeStageKey(config_, options_.budget.has_value(), resample.hex());
    RunOrLoad(
        "encode", encode,
        [&](const json& summary) {
          photometry_ = internal::LoadEncodeStage(env, summary, &patches_);
          return true;
        },
        [&](StageRun* run) {
          photometry_ = internal::RunEncodeStage(
              env, {.sampling_rms = [this](const PatchData& p) { return SamplingRms(p); }, .simulated = has_truth_},
              &patches_, run);
        });

    std::string reference_key;
    if (has_truth_ && config_.error_budget) {
      const StageKey reference = internal::ReferenceStageKey(manifest_, config_);
      reference_key = reference.hex();
      RunOrLoad(
          "reference", reference,
          [&](const json&) {
            internal::LoadReferenceStage(env, &patches_);
            return true;
          },
          [&](StageRun* run) {
            internal::RunReferenceStage(env, options_.stages.resample, truth_poses_, &patches_, run);
          });
    }
    Report(internal::ReportStageKey({.manifest = manifest_,
                                     .config = config_,
                                     .with_truth = has_truth_ && config_.error_budget,
                                     .patches = patches_,
                                     .calibrate_key = calibrate.hex(),
                                     .resample_key = resample.hex(),
                                     .encode_key = encode.hex(),
                                     .reference_key = reference_key}));
    log_("done in " + Fixed(SecondsSince(start), 1) + " s");
    WriteFileAtomic(ws_.dir() / "log.txt", log_.text());
    ws_.Commit();
    result_.out_dir = ws_.out_dir();
    return result_;
  }

 private:
  internal::StageEnv Env() {
    return {.manifest = manifest_,
            .config = config_,
            .dir = ws_.dir(),
            .log = [this](const std::string& line) { log_(line); },
            .progress = options_.progress};
  }

  void Take(internal::CalibrateStageOutput out) {
    calibration_ = std::move(out.calibration);
    calibrate_summary_ = std::move(out.summary);
  }

  // Loads a stage whose key and outputs the cache vouches for, else runs it
  // (its old outputs forgotten) and records it. `load` returns false for a
  // record that lacks what this version records: the stage runs again.
  void RunOrLoad(const std::string& stage, const StageKey& key, const std::function<bool(const json&)>& load,
                 const std::function<void(StageRun*)>& run) {
    if (std::optional<json> record = ws_.Reusable(stage, key)) {
      if (load(record->value("summary", json::object()))) {
        log_("stage " + stage + ": reused (key " + key.hex() + ")");
        result_.stages.push_back({stage, true, 0.0, key.hex()});
        return;
      }
    }
    ws_.Forget(stage);
    log_("stage " + stage + ": running (key " + key.hex() + ")");
    const Clock::time_point start = Clock::now();
    StageRun outcome;
    run(&outcome);
    End(stage, key, outcome.outputs, start, outcome.summary);
  }

  void End(const std::string& stage, const StageKey& key, const std::vector<std::string>& outputs,
           Clock::time_point start, const json& summary) {
    const double seconds = SecondsSince(start);
    ws_.Record(stage, key, outputs, seconds, summary);
    log_("stage " + stage + ": done in " + Fixed(seconds, 2) + " s");
    result_.stages.push_back({stage, false, seconds, key.hex()});
  }

  // The report stage: report.json is rewritten on every run (its stage list
  // covers this run), the rest only when the key changed.
  void Report(const StageKey& key) {
    // report.json is not among the hashed outputs: without it, or with one
    // written before the codes were, the stage cannot be reused.
    // One that does not parse is rewritten, not reused.
    std::optional<json> existing;
    if (fs::exists(ws_.dir() / "report.json")) {
      existing = json::parse(ReadFile(ws_.dir() / "report.json", 64 << 20), nullptr, /*allow_exceptions=*/false);
    }
    if (!existing || existing->is_discarded() || !internal::ReportHasCodes(*existing)) ws_.Forget("report");
    const bool reused = ws_.Reusable("report", key).has_value();
    if (reused) {
      log_("stage report: reused (key " + key.hex() + ")");
    } else {
      ws_.Forget("report");
      log_("stage report: running (key " + key.hex() + ")");
    }
    const Clock::time_point start = Clock::now();
    json report;
    std::vector<Figure> figures;
    if (reused) {
      report = std::move(*existing);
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
      report = std::move(built.report);
      figures = std::move(built.figures);
    }
    json stages = json::array();
    for (const StageOutcome& s : result_.stages) {
      stages.push_back({{"name", s.name}, {"reused", s.reused}, {"seconds", s.seconds}, {"key", s.key}});
    }
    stages.push_back({{"name", "report"}, {"reused", reused}, {"seconds", SecondsSince(start)}, {"key", key.hex()}});
    report["stages"] = stages;
    WriteFileAtomic(ws_.dir() / "report.json", report.dump(2) + "\n");
    if (reused) {
      result_.stages.push_back({"report", true, 0.0, key.hex()});
    } else {
      WriteReportHtml(ws_.dir() / "report.html", report, figures);
      std::vector<std::string> outputs = {"report.html"};
      for (const Figure& f : figures) outputs.push_back("figures/" + f.file_name());
      End("report", key, outputs, start, {{"figures", figures.size()}});
    }
    result_.report = std::move(report);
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
