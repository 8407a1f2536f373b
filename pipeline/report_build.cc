#include "pipeline/report_build.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "nfp/codec/photometry.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/format.h"
#include "nfp/viewer/standalone.h"
#include "nfp/io/npy.h"
#include "nfp/pipeline/error_budget.h"
#include "nfp/render/render.h"
#include "nfp/resample/photometry.h"
#include "pipeline/encode_options.h"
#include "pipeline/photometric_calibration.h"

namespace nfp::pipeline::internal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kReportFormatVersion = 1;
// Views in the report: nadir and one oblique 45 degrees off the normal
// (mu = sin 45 deg), the patch's diagonal filling this fraction of the width.
constexpr double kObliqueMu = 0.7071067811865476;
constexpr double kViewFill = 0.8;

double RelativeRms(const LightField& a, const LightField& b, double reference_rms) {
  return reference_rms > 0 ? RmsDifference(a, b) / reference_rms : 0.0;
}

double LuminousFluxDense(const LightField& f, const Patch& patch) {
  double sum = 0;
  if (f.channels() == 3) {
    for (int c = 0; c < 3; ++c)
      for (float x : f.channel(c)) sum += kLuminanceWeights[c] * x;
  } else {
    for (float x : f.channel(0)) sum += x;
  }
  return patch.FluxFromSum(sum, static_cast<double>(f.samples()));
}

// The camera centre of a camera_from_luminaire pose, in the luminaire frame (m).
Eigen::Vector3d CameraCentre(const acquisition::Pose& p) { return p.Inverse().translation; }

double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd d(a * b.transpose());
  return std::fabs(d.angle()) * 180.0 / M_PI;
}

json CalibrationJson(const calibration::Calibration& c, const json& summary,
                     const acquisition::CameraPosesRecord* truth) {
  json positions = json::array();
  for (size_t i = 0; i < c.positions.size(); ++i) {
    const calibration::PositionCalibration& p = c.positions[i];
    json j = {{"index", p.index}, {"used", p.used}, {"reason", p.reason}, {"corners", p.corners},
              {"rms_px", std::isfinite(p.rms_px) ? json(p.rms_px) : json(nullptr)}};
    if (truth && p.used && i < truth->true_camera_from_luminaire.size()) {
      const acquisition::Pose& t = truth->true_camera_from_luminaire[i];
      j["rotation_error_deg"] = RotationAngleDeg(p.camera_from_luminaire.rotation, t.rotation);
      j["centre_error_mm"] = 1000 * (CameraCentre(p.camera_from_luminaire) - CameraCentre(t)).norm();
    }
    positions.push_back(j);
  }
  json ladder = json::array();
  for (const calibration::ModelScore& s : c.ladder) {
    auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
    ladder.push_back({{"lens", calibration::LensModelName(s.lens)}, {"rig", calibration::RigModelName(s.rig)},
                      {"parameters", s.parameters}, {"train_rms_px", num(s.train_rms_px)},
                      {"holdout_rms_px", num(s.holdout_rms_px)}, {"max_significance", num(s.max_significance)},
                      {"monotonic", s.monotonic}, {"accepted", s.accepted}, {"verdict", s.verdict}});
  }
  auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json j = {{"usable", summary.value("usable", true)},
            {"message", summary.value("message", "")},
            // The message's degradations and the dropped views, each with its code.
            {"degradations", summary.value("degradations", json::array())},
            {"dropped_views", summary.value("dropped_views", json::array())},
            {"views_used", summary.value("views_used", 0)},
            {"views_dropped", summary.value("views_dropped", 0)},
            {"lens_model", calibration::LensModelName(c.lens_model)},
            {"rig_model", calibration::RigModelName(c.rig_model)},
            {"choice", c.choice},
            {"intrinsics", {{"fx", c.camera.fx}, {"fy", c.camera.fy}, {"cx", c.camera.cx}, {"cy", c.camera.cy},
                            {"distortion", c.camera.distortion}}},
            {"observations", c.observations},
            {"residual_rms_px", num(c.residual_rms_px)},
            {"residual_sigma_px", num(c.residual_sigma_px)},
            {"projection_sigma_px", num(c.projection_sigma_px)},
            {"ray_sigma_mm", num(c.ray_sigma_mm)},
            {"has_covariance", c.has_covariance()},
            {"ladder", ladder},
            {"positions", positions}};
  // Where the ladder's lens is not OpenCV's default: what that default changes (calibrate.h).
  if (summary.contains("opencv_default")) j["opencv_default"] = summary["opencv_default"];
  if (truth) {
    const acquisition::CameraIntrinsics& t = truth->true_camera;
    j["truth"] = {{"fx", t.fx}, {"fy", t.fy}, {"cx", t.cx}, {"cy", t.cy}, {"distortion", t.distortion},
                  {"fx_error_px", c.camera.fx - t.fx}, {"fy_error_px", c.camera.fy - t.fy},
                  {"cx_error_px", c.camera.cx - t.cx}, {"cy_error_px", c.camera.cy - t.cy}};
  }
  return j;
}

class ReportBuilder {
 public:
  explicit ReportBuilder(const ReportInputs& in)
      : manifest_(in.manifest), config_(in.config), calibration_(in.calibration),
        calibrate_summary_(in.calibrate_summary), truth_poses_(in.truth), has_truth_(in.truth != nullptr),
        patches_(in.patches), photometry_(in.photometry), held_out_(in.held_out), log_(in.log), dir_(in.dir) {}

  BuiltReport Build() {
    const fs::path work = dir_ / ".figures-work";
    fs::remove_all(work);
    fs::remove_all(dir_ / "figures");
    const bool with_truth = has_truth_ && config_.error_budget;
    report_ = {{"format", "nfp-report"},
               {"format_version", kReportFormatVersion},
               {"nfp_version", kPipelineVersion},
               {"capture", {{"directory", manifest_.directory.string()},
                            {"rig", manifest_.rig_name},
                            {"simulated", manifest_.simulated},
                            {"positions", manifest_.positions.size()},
                            {"intrinsics_views", manifest_.intrinsics.size()},
                            {"channels", manifest_.channels},
                            {"has_truth", has_truth_}}},
               {"config", config_.ToJson()},
               {"calibration", CalibrationJson(calibration_, calibrate_summary_, truth_poses_)}};
    // Held-out positions first: their cell-level residuals are the predicted
    // budget's sampling part.
    const HeldOutResult& held_out = held_out_();
    report_["held_out"] = held_out.report;
    report_["photometric_calibration"] = PhotometricCalibrationJson(manifest_, calibration_.camera);
    absolute_scale_ = AbsoluteScaleUncertainty(report_["photometric_calibration"]);
    if (held_out.figure) AddFigure(*held_out.figure);
    report_["patches"] = json::array();
    for (const PatchData& p : patches_) report_["patches"].push_back(PatchReport(p, with_truth, work));
    PositionFigure(work);
    if (!photometry_.is_null()) {
      report_["photometry"] = photometry_;
      AddAbsoluteScaleToFarField(absolute_scale_, &report_["photometry"]);
    }
    report_["figures"] = json::array();
    for (const Figure& f : figures_) report_["figures"].push_back("figures/" + f.file_name());
    fs::remove_all(work);
    return {std::move(report_), std::move(figures_)};
  }

 private:
  fs::path TruthFile(const PatchData& p) const { return internal::TruthFile(manifest_.directory, p.patch.name); }
  fs::path TruthNoiseFile(const PatchData& p) const {
    return internal::TruthNoiseFile(manifest_.directory, p.patch.name);
  }

  void AddFigure(Figure f) {
    fs::create_directories(dir_ / "figures");
    WriteFileAtomic(dir_ / "figures" / f.file_name(), f.svg.empty() ? f.png : f.svg);
    figures_.push_back(std::move(f));
  }

  json PatchReport(const PatchData& p, bool with_truth, const fs::path& work) {
    const std::string& n = p.patch.name;
    const LightField& measured = p.resampled.radiance;
    const LightField decoded = p.compressed.Decode();
    const codec::EncodeStats& stats = p.compressed.stats();
    json j = {{"name", n},
              {"grid", measured.shape().ToString()},
              {"channels", measured.channels()},
              {"resample", p.resample_summary},
              {"encode", p.encode}};
    // The predicted budget (no truth needed).
    PredictedBudget pred;
    pred.data_rms = measured.Rms();
    const double denom = pred.data_rms > 0 ? pred.data_rms : 1;
    pred.noise = RmsOfVariance(p.resampled.noise_variance) / denom;
    pred.calibration = RmsOfVariance(p.resampled.calibration_variance) / denom;
    pred.measurement = Quadrature({pred.noise, pred.calibration});
    pred.compression_equation5 = stats.predicted_rms / denom;
    const json& held_patches = std::as_const(report_)["held_out"]["patches"];  // const: no members made up
    if (held_patches.contains(n) && held_patches[n]["sampling_relative_rms"].is_number()) {
      pred.sampling = held_patches[n]["sampling_relative_rms"].get<double>();
    }
    pred.absolute_scale = absolute_scale_;
    pred.total = Quadrature({pred.measurement, std::isfinite(pred.sampling) ? pred.sampling : 0.0,
                             pred.compression_equation5, pred.absolute_scale});
    json budget = {{"predicted", pred.ToJson()}, {"truth", nullptr}};
    const codec::Flux flux = codec::TotalFlux(p.compressed);
    json flux_json = {{"compressed_lm", flux.luminous_lm}, {"measured_lm", LuminousFluxDense(measured, p.patch)},
                      {"scale_uncertainty_lm", flux.luminous_lm * absolute_scale_},
                      {"truth_lm", nullptr}, {"relative_difference", nullptr}};
    json rd = json::array();
    std::vector<Series> rd_series;

    LightField truth, truth_full;  // on the pipeline's grid; on the truth's own grid
    if (with_truth) {
      const LightField raw = io::ReadLightFieldNpy(TruthFile(p));
      truth = TruthOnGrid(raw, measured.shape(), measured.channels(), TruthFile(p).string());
      truth_full = TruthOnGrid(raw, raw.shape(), measured.channels(), TruthFile(p).string());
      TruthBudget t;
      t.truth_rms = truth.Rms();
      t.resample_true_calibration = RelativeRms(p.true_calibration, truth, t.truth_rms);
      t.resample_estimated_calibration = RelativeRms(measured, truth, t.truth_rms);
      t.resample_nominal_calibration = RelativeRms(p.nominal_calibration, truth, t.truth_rms);
      t.calibration_part = std::sqrt(std::max(0.0, t.resample_estimated_calibration * t.resample_estimated_calibration -
                                                       t.resample_true_calibration * t.resample_true_calibration));
      t.compression_equation5 = t.truth_rms > 0 ? stats.predicted_rms / t.truth_rms : 0;
      t.compression_measured = RelativeRms(decoded, measured, t.truth_rms);
      t.total_measured = RelativeRms(decoded, truth, t.truth_rms);
      t.total_predicted = Quadrature({t.resample_estimated_calibration, t.compression_equation5});
      if (fs::exists(TruthNoiseFile(p)) && t.truth_rms > 0) {
        const LightField noise = TruthNoiseOnGrid(io::ReadLightFieldNpy(TruthNoiseFile(p)), measured.shape(),
                                                  measured.channels(), TruthNoiseFile(p).string());
        t.truth_noise = RmsOfVariance(noise) / t.truth_rms;
      }
      budget["truth"] = t.ToJson();
      // Where the resampling error lives: in the cells no camera covers (left
      // zero) or in the covered ones; and the flux the covered cells carry.
      double covered2 = 0, uncovered2 = 0, covered_y = 0;
      const std::vector<uint8_t>& cov = p.resampled.coverage;
      for (int ch = 0; ch < truth.channels(); ++ch) {
        const double w = truth.channels() == 3 ? kLuminanceWeights[ch] : (ch == 0 ? 1.0 : 0.0);
        for (int64_t i = 0; i < truth.samples(); ++i) {
          const double d = double(measured.channel(ch)[i]) - truth.channel(ch)[i];
          (cov[i] ? covered2 : uncovered2) += d * d;
          if (cov[i]) covered_y += w * truth.channel(ch)[i];
        }
      }
      const double cells = double(truth.samples()) * truth.channels();
      budget["truth"]["resample_estimated_covered_cells"] = std::sqrt(covered2 / cells) / t.truth_rms;
      budget["truth"]["resample_estimated_uncovered_cells"] = std::sqrt(uncovered2 / cells) / t.truth_rms;
      flux_json["truth_covered_cells_lm"] = p.patch.FluxFromSum(covered_y, double(truth.samples()));
      // The truth file is RGB; its luminous flux is the truth's (the box
      // average down to the grid keeps the mean, so either grid gives it).
      const double truth_lm = LuminousFluxDense(raw, p.patch);
      flux_json["truth_lm"] = truth_lm;
      flux_json["relative_difference"] = truth_lm > 0 ? (flux.luminous_lm - truth_lm) / truth_lm : 0.0;
      log_("  " + n + " error budget: resampling " + Percent(t.resample_true_calibration) + " (true calibration), " +
           Percent(t.resample_estimated_calibration) + " (estimated), " + Percent(t.resample_nominal_calibration) +
           " (nominal); compression " + Percent(t.compression_equation5) + " (equation 5), " +
           Percent(t.compression_measured) + " (measured); total " + Percent(t.total_measured) + " measured, " +
           Percent(t.total_predicted) + " predicted");
      // Rate-distortion: total error against file size per calibration quality.
      for (const auto& [quality, field] : {std::pair<const char*, const LightField*>{"true calibration", &p.true_calibration},
                                           {"estimated calibration", &measured},
                                           {"nominal rig", &p.nominal_calibration}}) {
        Series s{quality, {}, {}};
        for (double r : config_.rate_distortion) {
          json chosen;
          const codec::EncodeOptions o =
              EncodeOptionsFor(config_, {BudgetChoice::Kind::kRelativeRms, r, 0}, p.patch, 0, 0, &chosen);
          const codec::CompressedLightField c = codec::CompressedLightField::Encode(*field, o);
          const uint64_t bytes = codec::SerializeWlf(c, o.zstd_level).size();
          const double total = RelativeRms(c.Decode(), truth, t.truth_rms);
          rd.push_back({{"calibration", quality}, {"relative_rms_budget", r}, {"bytes", bytes},
                        {"compression_relative_rms", t.truth_rms > 0 ? c.stats().predicted_rms / t.truth_rms : 0.0},
                        {"total_relative_rms", total}});
          s.x.push_back(double(bytes));
          s.y.push_back(total);
        }
        rd_series.push_back(s);
      }
    } else {
      log_("  " + n + " error budget (predicted): noise " + Percent(pred.noise) + ", calibration " + Percent(pred.calibration) +
           ", compression " + Percent(pred.compression_equation5) + " (equation 5); total " + Percent(pred.total));
      Series s{"estimated calibration (predicted total)", {}, {}};
      for (double r : config_.rate_distortion) {
        json chosen;
        const codec::EncodeOptions o =
            EncodeOptionsFor(config_, {BudgetChoice::Kind::kRelativeRms, r, 0}, p.patch, 0, 0, &chosen);
        const codec::CompressedLightField c = codec::CompressedLightField::Encode(measured, o);
        const uint64_t bytes = codec::SerializeWlf(c, o.zstd_level).size();
        const double total = Quadrature({pred.measurement, c.stats().predicted_rms / denom});
        rd.push_back({{"calibration", "estimated calibration"}, {"relative_rms_budget", r}, {"bytes", bytes},
                      {"compression_relative_rms", c.stats().predicted_rms / denom}, {"total_relative_rms", total},
                      {"predicted", true}});
        s.x.push_back(double(bytes));
        s.y.push_back(total);
      }
      rd_series.push_back(s);
    }
    j["budget"] = budget;
    j["flux"] = flux_json;
    j["rate_distortion"] = rd;
    j["coverage"] = {{"cells", measured.samples()},
                     {"covered", p.resample_summary.value("covered_cells", int64_t{0})},
                     {"uncovered", p.resample_summary.value("uncovered_cells", int64_t{0})}};
    json views = json::array();
    PatchFigures(p, decoded, truth, truth_full, rd_series, with_truth, work, &views);
    j["views"] = views;
    return j;
  }

  void PatchFigures(const PatchData& p, const LightField& decoded, const LightField& truth,
                    const LightField& truth_full, const std::vector<Series>& rd, bool with_truth,
                    const fs::path& work, json* views) {
    const std::string& n = p.patch.name;
    const GridShape& g = decoded.shape();
    const std::string unit = "cd/m^2";
    // Figure 6: perspective views from the compressed file beside truth (or
    // the measurement before compression) and their difference (nfp::render).
    const LightField& reference = with_truth ? truth_full : p.resampled.radiance;
    const std::string reference_name = with_truth ? "truth" : "measured (before compression)";
    const double diag = std::hypot(p.patch.width_m, p.patch.height_m);
    const double distance = std::max(manifest_.gantry.arm_length_m, 2 * diag);
    const double fov_deg = 2 * std::atan(0.5 * diag / (kViewFill * distance)) * 180 / M_PI;
    const Eigen::Vector3d centre = p.patch.PointAt(0.5, 0.5);
    const int width = config_.view_size_px, height = std::max(16, config_.view_size_px * 3 / 4);
    for (const auto& [dname, kappa] : {std::pair<const char*, double>{"nadir", 0.5}, {"oblique", KappaFromMu(kObliqueMu)}}) {
      const Eigen::Vector3d d = DirectionAt(p.patch, kappa, 0.5);
      const render::LookAtCamera cam =
          render::MakeLookAtCamera(centre + distance * d, centre, p.patch.bitangent(), fov_deg, width, height);
      render::RenderOptions ro;
      ro.threads = config_.threads;
      const render::View compressed = render::RenderLightFieldView(p.compressed, p.patch, cam.intrinsics,
                                                                   cam.camera_from_luminaire, ro);
      const render::View ref = render::RenderLightFieldView(reference, p.patch, cam.intrinsics,
                                                            cam.camera_from_luminaire, ro);
      const render::Comparison cmp = render::MakeComparison(ref, compressed);
      const fs::path png = work / (n + "_" + dname + ".png");
      fs::create_directories(work);
      render::WritePng8(png, cmp.picture);
      views->push_back({{"direction", dname}, {"kappa", kappa}, {"lambda", 0.5}, {"distance_m", distance},
                        {"fov_deg", fov_deg}, {"width_px", width}, {"height_px", height},
                        {"reference", reference_name}, {"rms_difference", cmp.rms_difference},
                        {"rms_reference", cmp.rms_truth}, {"max_abs_difference", cmp.max_abs_difference},
                        {"relative_rms", cmp.rms_truth > 0 ? cmp.rms_difference / cmp.rms_truth : 0.0}});
      AddFigure({.id = n + "_view_" + dname,
                 .title = "View " + std::string(dname) + ": " + reference_name + " | compressed | difference",
                 .caption = "The patch seen by a pinhole camera " + Fixed(distance, 2) + " m away along (kappa " +
                            Fixed(kappa, 2) + ", lambda 0.50): " + reference_name + ", rendered from " + n +
                            ".wlf, and |dY| in false colour (top of the scale " + Fixed(cmp.difference_scale, 3) +
                            " cd/m^2). Relative RMS difference " +
                            Percent(cmp.rms_truth > 0 ? cmp.rms_difference / cmp.rms_truth : 0.0) + ".",
                 .png = ReadFile(png, 64 << 20)});
    }
    // Marginal error maps.
    ErrorMaps maps;
    std::string what;
    if (with_truth) {
      maps = MarginalRmsMaps(decoded, truth);
      what = "RMS error of the compressed field against truth";
    } else {
      LightField sigma(g, decoded.channels());
      for (size_t i = 0; i < sigma.data().size(); ++i) {
        sigma.data()[i] = std::sqrt(std::max(0.0f, p.resampled.noise_variance.data()[i] +
                                                        p.resampled.calibration_variance.data()[i]));
      }
      maps = MarginalRmsMaps(sigma, LightField(g, decoded.channels()));
      what = "predicted RMS uncertainty (image noise and calibration)";
    }
    AddFigure({n + "_error_uv", "Error over (u, v)", "The " + what + " at each patch position, RMS over directions.",
               HeatMapSvg({.title = "RMS error over (u, v)", .xlabel = "u", .ylabel = "v", .cblabel = unit,
                           .width = g.nu(), .height = g.nv(), .values = maps.uv}, work, n + "_euv")});
    AddFigure({n + "_error_kl", "Error over (kappa, lambda)",
               "The " + what + " per direction, RMS over the patch; the direction disk is inscribed in the square.",
               HeatMapSvg({.title = "RMS error over (kappa, lambda)", .xlabel = "kappa", .ylabel = "lambda",
                           .cblabel = unit, .width = g.nk(), .height = g.nl(), .values = maps.kl}, work, n + "_ekl")});
    AddFigure({n + "_rate_distortion", "Rate-distortion",
               with_truth ? "Total relative RMS error against truth versus file size, encoding the field resampled "
                            "with the true calibration, the estimated one and the nominal rig: where the curves "
                            "flatten, the measurement, not compression, limits the error."
                          : "Predicted total relative RMS error (measurement uncertainty and equation 5 in "
                            "quadrature) versus file size.",
               LinePlotSvg({.title = "total error vs file size", .xlabel = "file size (bytes)",
                            .ylabel = "total relative RMS error", .log_x = true, .log_y = true, .series = rd},
                           work, n + "_rd")});
  }

  void PositionFigure(const fs::path& work) {
    Series rms{"reprojection RMS (px)", {}, {}};
    for (const calibration::PositionCalibration& p : calibration_.positions) {
      if (p.used && std::isfinite(p.rms_px)) {
        rms.x.push_back(p.index);
        rms.y.push_back(p.rms_px);
      }
    }
    if (rms.x.empty()) return;
    AddFigure({"positions_residuals", "Per-position residuals",
               "Reprojection RMS of the board corners at each gantry position, after calibration.",
               LinePlotSvg({.title = "per-position reprojection RMS", .xlabel = "position", .ylabel = "RMS (px)",
                            .boxes = true, .series = {rms}}, work, "positions")});
    if (!has_truth_) return;
    Series centre{"camera centre error (mm)", {}, {}};
    const json& positions = report_["calibration"]["positions"];
    for (const json& p : positions) {
      if (p.contains("centre_error_mm")) {
        centre.x.push_back(p["index"].get<double>());
        centre.y.push_back(p["centre_error_mm"].get<double>());
      }
    }
    if (centre.x.empty()) return;
    AddFigure({"positions_pose_error", "Per-position pose error (against truth)",
               "Distance between the estimated and the true camera centre at each position.",
               LinePlotSvg({.title = "camera centre error", .xlabel = "position", .ylabel = "error (mm)",
                            .boxes = true, .series = {centre}}, work, "centres")});
  }

  const acquisition::CaptureManifest& manifest_;
  const PipelineConfig& config_;
  const calibration::Calibration& calibration_;
  const json& calibrate_summary_;
  const acquisition::CameraPosesRecord* truth_poses_;
  const bool has_truth_;
  const std::vector<PatchData>& patches_;
  const json& photometry_;
  const std::function<const HeldOutResult&()>& held_out_;
  const std::function<void(const std::string&)>& log_;
  const fs::path dir_;
  double absolute_scale_ = 0;  // the photometric calibration's absolute scale, relative standard uncertainty
  json report_;
  std::vector<Figure> figures_;
};

}  // namespace

BuiltReport BuildReport(const ReportInputs& inputs) { return ReportBuilder(inputs).Build(); }

bool ReportHasCodes(const nlohmann::json& report) {
  const json calibration = report.value("calibration", json::object()), held_out = report.value("held_out", json::object());
  return calibration.contains("degradations") && calibration.contains("dropped_views") && held_out.contains("status");
}

StageKey ReportStageKey(const ReportKeyInputs& in) {
  StageKey key("report");
  key.Add("version", kPipelineVersion);
  // report.html's own layout, apart from the pipeline's version (which would
  // run every stage again): 2 embeds the viewer, where the build has it.
  key.Add("page", viewer::HasStandalonePage() ? "2 viewer embedded" : "2 viewer linked");
  key.Add("calibrate", in.calibrate_key);
  key.Add("resample", in.resample_key);
  key.Add("encode", in.encode_key);
  key.Add("reference", in.reference_key);
  key.AddJson("config", in.config.SectionJson("report"));
  key.Add("error_budget", in.with_truth ? "truth" : "predicted");
  if (in.with_truth) {
    for (const PatchData& p : in.patches) {
      const std::string& n = p.patch.name;
      key.AddFile("truth/lightfield_" + n + ".npy", TruthFile(in.manifest.directory, n));
      const fs::path noise = TruthNoiseFile(in.manifest.directory, n);
      if (fs::exists(noise)) key.AddFile("truth/lightfield_" + n + "_noise_variance.npy", noise);
    }
  }
  return key;
}

fs::path TruthFile(const fs::path& capture_dir, const std::string& patch) {
  return capture_dir / "truth" / ("lightfield_" + patch + ".npy");
}

fs::path TruthNoiseFile(const fs::path& capture_dir, const std::string& patch) {
  return capture_dir / "truth" / ("lightfield_" + patch + "_noise_variance.npy");
}

}  // namespace nfp::pipeline::internal
