// The stage runner with stand-in stages: the calibration taken from truth/
// and a "resampling" that is the true light field plus seeded Gaussian noise
// of a known variance. What is tested is the runner (stage order, reuse by
// content hash, all-or-nothing output, report files, budget arithmetic on
// the real codec); the real calibration and resampling are exercised end to
// end in tests/pipeline_e2e_test.cc.
#include "nfp/pipeline/pipeline.h"

#include <gtest/gtest.h>

#include "nfp/test_support/rig_text.h"
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <string_view>
#include <utility>

#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/acquisition/rig.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/npy.h"
#include "nfp/pipeline/error_budget.h"
#include "nfp/photometry/luminaire_files.h"
#include "nfp/photometry/tm25.h"
#include "nfp/viewer/standalone.h"
#include "nfp/pipeline/report.h"
#include "nfp/resample/grid_support.h"
#include "tests/json_schema_check.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The stand-in's noise, relative to the field's RMS.
constexpr double kStandInNoise = 0.03;
constexpr double kStandInFxChange_px = 1.5;  // the stand-in calibration's comparison with OpenCV's default lens
// Measured total against the quadrature prediction: the compression error is
// uncorrelated with independent noise, so they add in quadrature up to the
// sampling spread of a few thousand cells (issue 6 asks for 20 %).
constexpr double kQuadratureTolerance = 0.2;

using test_support::Replace;

std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = ReadFile(e.path(), 64 << 20);
  }
  return out;
}

class Runner : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("nfp_pipeline_test_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    std::string rig = ReadFile(fs::path(NFP_SOURCE_DIR) / "sim_rigs/default.yaml", 1 << 20);
    rig = Replace(rig, "count: 80", "count: 4");
    rig = Replace(rig, "views: 12", "views: 1");
    rig = test_support::ShrinkDefaultCamera(rig, 10);
    rig = Replace(rig, "luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.004]");
    const fs::path rig_file = *root_ / "rig.yaml";
    WriteFileAtomic(rig_file, rig);
    const fs::path scene_file = fs::path(NFP_SOURCE_DIR) / "configs/scenes/lamp.yaml";
    acquisition::SimulateOptions options;
    options.truth_grid = GridShape{{8, 8, 8, 8}};
    options.truth_first_samples = 2;
    options.truth_target_noise = 0;
    options.luminance_subsamples_per_axis = 1;
    options.target_subsamples_per_axis = 1;
    acquisition::SimulateCapture(acquisition::LoadRigSpec(rig_file), acquisition::LoadScene(scene_file), rig_file,
                                 scene_file, *root_ / "capture", options);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }

  static PipelineConfig Config() {
    PipelineConfig c = ParsePipelineConfig(
        "format_version: 1\nname: test\ngrid: {u: 4, v: 4, kappa: 8, lambda: 8}\n"
        "resample: {calibration_draws: 0}\n"
        "encode: {budget: relative_rms, budget_value: 0.05}\n"
        "report: {rate_distortion: [0.02, 0.1], held_out_positions: 0, view_size_px: 32}\n",
        "test.yaml");
    c.threads = 2;
    return c;
  }

  static ProcessOptions StandIns(int* calibrations, int* resamplings) {
    ProcessOptions o;
    o.stages.calibrate = [calibrations](const acquisition::CaptureManifest& m, const calibration::DetectOptions&,
                                        const calibration::CalibrateOptions&, calibration::CalibrateSummary* s,
                                        const calibration::CalibrateProgress&) {
      ++*calibrations;
      const acquisition::CameraPosesRecord r = acquisition::ReadCameraPosesYaml(m.directory / "truth/camera_poses.yaml");
      s->usable = true;
      s->views_used = static_cast<int>(r.angles.size());
      // As CalibrateCapture says it when the ladder stops short of OpenCV's default lens.
      s->opencv_default = {.differs = true, .opencv_default = r.true_camera, .fx_change_px = kStandInFxChange_px,
                           .cx_change_px = 0.25, .cy_change_px = -0.5, .fx_change_sigmas = 2.0,
                           .cx_change_sigmas = std::nan(""), .cy_change_sigmas = -1.0,
                           .text = "the ladder chose k1, not OpenCV's default"};
      // One stated degradation and one dropped view, each with its code.
      s->message = "started from the nominal camera";
      s->degradations = {{calibration::DegradationCode::kNominalStart, s->message}};
      s->views = {{.image = "intrinsics/0000.png", .used = false, .reason = "board not found",
                   .drop = calibration::DropCode::kDetection}};
      s->views_dropped = 1;
      return calibration::KnownCalibration(r.true_camera, r.true_camera_from_luminaire, r.angles);
    };
    o.stages.resample = [resamplings](const acquisition::CaptureManifest& m, const calibration::Calibration&,
                                      const Patch& patch, const resample::ResampleOptions& ro,
                                      const resample::ResampleProgress&) {
      ++*resamplings;
      const LightField truth = io::ReadLightFieldNpy(m.directory / "truth" / ("lightfield_" + patch.name + ".npy"));
      resample::ResampledLightField r;
      r.radiance = TruthOnGrid(truth, ro.grid, 1, "truth");
      const double sigma = kStandInNoise * r.radiance.Rms();
      std::mt19937_64 rng(ro.seed + *resamplings);
      std::normal_distribution<double> noise(0, sigma);
      for (float& x : r.radiance.data()) x += static_cast<float>(noise(rng));
      r.noise_variance = LightField(ro.grid, 1);
      for (float& v : r.noise_variance.data()) v = static_cast<float>(sigma * sigma);
      r.calibration_variance = LightField(ro.grid, 1);
      r.coverage.assign(ro.grid.samples(), 1);
      r.summary.cells = r.summary.covered_cells = ro.grid.samples();
      return r;
    };
    return o;
  }

  static fs::path* root_;
};
fs::path* Runner::root_ = nullptr;

TEST_F(Runner, WritesEveryOutputAndTheBudgetAddsUp) {
  int calibrations = 0, resamplings = 0;
  const fs::path out = *root_ / "out_budget";
  const ProcessResult r = Process(*root_ / "capture", Config(), out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(calibrations, 1);
  EXPECT_EQ(resamplings, 3);  // estimated, then true and nominal for the reference stage
  for (const char* f : {"calibration.yaml", "lightfield_opening.npy", "noise_variance_opening.npy",
                        "calibration_variance_opening.npy", "coverage_opening.npy", "opening.wlf", "report.json",
                        "report.html", "log.txt", ".stages/calibrate.json", ".stages/report.json",
                        "reference/lightfield_opening_true_calibration.npy", "figures/opening_rate_distortion.svg",
                        "figures/opening_view_nadir.png"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  }
  const json report = json::parse(ReadFile(out / "report.json", 64 << 20));
  const json schema = json::parse(ReadFile(fs::path(NFP_SOURCE_DIR) / "docs/report-schema.json", 1 << 20));
  const std::vector<std::string> errors = testing_support::JsonSchemaErrors(schema, report);
  EXPECT_TRUE(errors.empty()) << errors.size() << " schema errors, first: " << errors.front();
  // The check can fail: a report without its patches does not validate.
  json broken = report;
  broken["patches"][0].erase("flux");
  broken["stages"][0]["key"] = "not hex";
  broken["held_out"]["patches"]["opening"] = {{"positions", 1}};  // a map member without its sampling figure
  EXPECT_EQ(testing_support::JsonSchemaErrors(schema, broken).size(), 3u);
  // The calibration's comparison with OpenCV's default lens, as the calibrate stage gave it.
  const json& opencv = report["calibration"]["opencv_default"];
  EXPECT_EQ(opencv["fx_change_px"].get<double>(), kStandInFxChange_px);
  EXPECT_TRUE(opencv["cx_change_sigmas"].is_null());  // no standard error: null, not NaN
  EXPECT_EQ(opencv["text"], "the ladder chose k1, not OpenCV's default");
  // Codes beside the words: the calibrate stage's degradation and dropped view, the held-out check's status.
  const json& degradations = report["calibration"]["degradations"];
  ASSERT_EQ(degradations.size(), 1u);
  EXPECT_EQ(degradations[0]["code"], "nominal_start");
  const json& dropped = report["calibration"]["dropped_views"];
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0]["code"], "detection");
  EXPECT_EQ(dropped[0]["image"], "intrinsics/0000.png");
  EXPECT_TRUE(dropped[0]["position"].is_null());  // an intrinsics view
  EXPECT_EQ(report["held_out"]["status"], "not_asked_for");  // report.held_out_positions: 0
  const json& t = report["patches"][0]["budget"]["truth"];
  ASSERT_TRUE(t.is_object());
  // The stand-in adds exactly kStandInNoise of the (noisy field's) RMS.
  EXPECT_NEAR(t["resample_estimated_calibration"].get<double>(), kStandInNoise, 0.2 * kStandInNoise);
  const double measured = t["total_measured"], predicted = t["total_predicted"];
  EXPECT_NEAR(measured, predicted, kQuadratureTolerance * predicted);
  // Equation 5 is exact: the measured compression error equals it.
  EXPECT_NEAR(t["compression_measured"].get<double>(), t["compression_equation5"].get<double>(),
              1e-5 * t["compression_equation5"].get<double>() + 1e-7);
  const std::string html = ReadFile(out / "report.html", 64 << 20);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("<p>vs OpenCV: the ladder chose k1, not OpenCV's default</p>"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  // The full viewer is a command away: `nfp view` with the report's own .wlf files.
  EXPECT_NE(html.find("<code>nfp view opening.wlf</code> in this folder"), std::string::npos);
  // The interactive view is nfp view's standalone page for those files, in an
  // iframe's srcdoc (one viewer, not a second one); the report's own
  // document runs nothing and fetches nothing.
  std::string report_alone = html;
  if (viewer::HasStandalonePage()) {
    const std::string attribute = "srcdoc=\"";
    const size_t frame = html.find("<iframe id=\"viewer\"");
    ASSERT_NE(frame, std::string::npos);
    const size_t begin = html.find(attribute, frame) + attribute.size(), end = html.find('"', begin);
    ASSERT_NE(end, std::string::npos);
    // The attribute's text unescaped (the report escapes & < > " in it).
    std::string page;
    for (size_t i = begin; i < end; ++i) {
      bool entity = false;
      for (const auto& [name, c] : {std::pair{"&quot;", '"'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&amp;", '&'}}) {
        const std::string_view e(name);
        if (html.compare(i, e.size(), e) == 0) {
          page += c;
          i += e.size() - 1;
          entity = true;
          break;
        }
      }
      if (!entity) page += html[i];
    }
    EXPECT_EQ(page, viewer::StandalonePage({out / "opening.wlf"}, uint64_t{32} << 20, {"opening.wlf"}));
    report_alone.erase(begin, end - begin);
  } else {
    EXPECT_NE(html.find("Not embedded here: this build has no WebAssembly renderer"), std::string::npos);
  }
  EXPECT_EQ(report_alone.find("<script"), std::string::npos);
  EXPECT_EQ(report_alone.find("http://"), report_alone.find("http://www.w3.org"));  // only SVG namespaces
}

// grid: auto resolves to the capped finest grid of resample/grid_support.h
// for the calibration the run used, and the report says what the capture supports beside the grid it used.
TEST_F(Runner, GridAutoResolvesToTheCappedSupportedGrid) {
  int calibrations = 0, resamplings = 0;
  PipelineConfig c = Config();
  c.grid_auto = true;
  c.grid_max_cells = 256;  // within the stand-in truth's 8x8x8x8
  const fs::path out = *root_ / "out_auto";
  Process(*root_ / "capture", c, out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(resamplings, 3);  // no pilot: the support is the calibration's geometry

  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(*root_ / "capture");
  const acquisition::CameraPosesRecord r = acquisition::ReadCameraPosesYaml(m.directory / "truth/camera_poses.yaml");
  const calibration::Calibration truth = calibration::KnownCalibration(r.true_camera, r.true_camera_from_luminaire, r.angles);
  const Patch& patch = m.patches.at(0);
  const resample::GridSupport support =
      resample::SupportedGrid(resample::MeasureCaptureSampling(truth, patch), patch);
  const GridShape expected = resample::CapGrid(support.finest, 256, patch);

  const json report = json::parse(ReadFile(out / "report.json", 64 << 20));
  const json& p = report["patches"][0];
  EXPECT_EQ(p["grid"], expected.ToString());
  const json& g = p["resample"]["grid_support"];
  EXPECT_EQ(g["used"], json({expected.nu(), expected.nv(), expected.nk(), expected.nl()}));
  EXPECT_EQ(g["finest"], json({support.finest.nu(), support.finest.nv(), support.finest.nk(), support.finest.nl()}));
  EXPECT_EQ(g["cameras"], support.sampling.cameras);
  EXPECT_TRUE(g["finer_than_supported"].is_null());  // the cap only ever coarsens
}

// export: the far-field tables beside the .wlf, readable by the project's
// strict readers, their flux in report.json against the .wlf's own.
TEST_F(Runner, WritesTheFarFieldTablesWhenAsked) {
  int calibrations = 0, resamplings = 0;
  PipelineConfig c = Config();
  c.export_ies = c.export_ldt = true;
  c.export_c_step_deg = 15;  // the stand-in's 8x8 direction cells resolve no finer
  c.export_gamma_step_deg = 10;
  const fs::path out = *root_ / "out_export";
  const ProcessResult r = Process(*root_ / "capture", c, out, StandIns(&calibrations, &resamplings));
  ASSERT_TRUE(r.report.contains("photometry")) << r.report.dump(2).substr(0, 2000);
  const json& ph = r.report["photometry"];
  EXPECT_EQ(ph["files"], json({"opening.ies", "opening.ldt"}));
  const photometry::IesFile ies = photometry::ParseIes(ReadFile(out / "opening.ies", 1 << 20), "opening.ies");
  const photometry::EulumdatFile ldt = photometry::ParseEulumdat(ReadFile(out / "opening.ldt", 1 << 20), "opening.ldt");
  EXPECT_EQ(ies.lumens_per_lamp, -1.0);  // absolute photometry, as LM-63 asks of a measured luminaire
  EXPECT_EQ(ies.file_generation, 1.00010);  // simulated data (the capture has truth/)
  ASSERT_EQ(ldt.lamp_sets.size(), 1u);
  EXPECT_NEAR(ldt.lamp_sets[0].flux_lm, ph["table_flux_lm"].get<double>(), 0.05 + 1e-3 * ldt.lamp_sets[0].flux_lm);
  // The table against the .wlf: the angle grid's quadrature and the
  // table's interpolation, a few percent at 15 x 10 degrees on an 8x8
  // direction grid (a regression ceiling, not a claim of accuracy: the
  // accuracy is measured in photometry_test and docs/photometry.md).
  const double table = ph["table_flux_lm"], wlf = ph["wlf_flux_lm"];
  EXPECT_NEAR(table / wlf, 1.0, 0.05) << ph.dump(2);
  // Changing only the export reruns the encode stage (it writes the
  // tables) and the report, not the resampling.
  c.export_ldt = false;
  const ProcessResult again = Process(*root_ / "capture", c, out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(again.report["photometry"]["files"], json({"opening.ies"}));
  EXPECT_FALSE(fs::exists(out / "opening.ldt"));
  // report.html's polar curves are the table the IES file holds: C0 and C90
  // read back from the file by the strict reader (7 significant digits).
  const json& polar = ph["polar_cd"];
  ASSERT_EQ(polar["gamma_deg"].size(), ies.table.gamma_deg.size());
  for (size_t g = 0; g < ies.table.gamma_deg.size(); ++g)
    for (int plane : {0, 90}) {
      const double file = ies.table.Interpolate(plane, ies.table.gamma_deg[g]);
      EXPECT_NEAR(polar["c" + std::to_string(plane)][g].get<double>(), file, 1e-6 * ies.table.MaxCandela())
          << plane << " " << g;
    }
  const std::string html = ReadFile(out / "report.html", 64 << 20);
  EXPECT_NE(html.find("id=\"polar\"><h3>Far-field intensity, polar curves"), std::string::npos);
  const size_t svg = html.find("id=\"polar\"");
  ASSERT_NE(svg, std::string::npos);
  const std::string curves = html.substr(svg, html.find("</svg>", svg) - svg);
  EXPECT_NE(curves.find("<path d=\"M"), std::string::npos);
  EXPECT_EQ(curves.find("nan"), std::string::npos);  // every coordinate of the curves is a number
  // The far field's inverse-square law converges on the near field with
  // distance: its difference at 10x the size is below a fifth of that at
  // 0.25x (a finite source; measured 1.5 % against 103 % on the stand-in).
  const json& rows = ph["near_far"];
  ASSERT_EQ(rows.size(), 6u);
  const double near_diff = rows[0]["far_relative_rms_difference"], far_diff = rows[5]["far_relative_rms_difference"];
  EXPECT_LT(far_diff, 0.2 * near_diff) << rows.dump();
  EXPECT_NE(html.find("far field against near field"), std::string::npos);
}

// export: tm25 writes the luminaire's ray file beside the .wlf: declared
// counts and sizes, its flux against the .wlf's, the report's summary.
TEST_F(Runner, WritesTheRayFileWhenAsked) {
  int calibrations = 0, resamplings = 0;
  PipelineConfig c = Config();
  c.export_tm25 = true;
  c.export_tm25_rays = 20000;
  const fs::path out = *root_ / "out_rays";
  const ProcessResult r = Process(*root_ / "capture", c, out, StandIns(&calibrations, &resamplings));
  const json& ph = r.report["photometry"];
  EXPECT_EQ(ph["files"], json({"opening.ray"}));
  photometry::Tm25Reader reader(out / "opening.ray");
  const photometry::Tm25Header& h = reader.header();
  EXPECT_EQ(h.rays, 20000u);
  EXPECT_EQ(h.creation_method, 0);  // simulation: the capture has truth/
  EXPECT_EQ(fs::file_size(out / "opening.ray"), h.ray_offset + 20000 * h.record_bytes());
  EXPECT_EQ(ph["tm25"]["bytes"].get<uint64_t>(), fs::file_size(out / "opening.ray"));
  // The rays carry the .wlf's flux, to float rounding of each ray's share.
  const double rays = ph["tm25"]["ray_flux_lm"], wlf = ph["wlf_flux_lm"];
  EXPECT_NEAR(h.luminous_flux_lm, rays, 1e-6 * rays);
  EXPECT_NEAR(rays, wlf, 1e-6 * wlf);
  const json schema = json::parse(ReadFile(fs::path(NFP_SOURCE_DIR) / "docs/report-schema.json", 1 << 20));
  const std::vector<std::string> errors = testing_support::JsonSchemaErrors(schema, r.report);
  EXPECT_TRUE(errors.empty()) << errors.size() << " schema errors, first: " << errors.front();
  EXPECT_NE(ReadFile(out / "report.html", 64 << 20).find("TM-25-13 ray file <code>opening.ray</code>: 20000 rays"),
            std::string::npos);
}

TEST_F(Runner, ReusesUnchangedStagesAndRedoesChangedOnes) {
  int calibrations = 0, resamplings = 0;
  const fs::path out = *root_ / "out_reuse";
  Process(*root_ / "capture", Config(), out, StandIns(&calibrations, &resamplings));
  ASSERT_EQ(calibrations, 1);
  ASSERT_EQ(resamplings, 3);
  const ProcessResult again = Process(*root_ / "capture", Config(), out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(calibrations, 1);
  EXPECT_EQ(resamplings, 3);
  for (const StageOutcome& s : again.stages) EXPECT_TRUE(s.reused) << s.name;
  EXPECT_EQ(again.stages.size(), 5u);  // each stage once, the reused report too
  EXPECT_EQ(again.report["stages"].size(), 5u);
  EXPECT_NE(ReadFile(out / "log.txt", 1 << 20).find("stage resample: reused"), std::string::npos);

  // A calibrate record and a report.json from before the codes were
  // recorded are made again; the keys are unchanged, so resample, encode
  // and reference are reused.
  json record = json::parse(ReadFile(out / ".stages/calibrate.json", 1 << 20));
  ASSERT_TRUE(record["summary"].contains("degradations"));
  record["summary"].erase("degradations");
  WriteFileAtomic(out / ".stages/calibrate.json", record.dump());
  json old_report = json::parse(ReadFile(out / "report.json", 64 << 20));
  old_report["calibration"].erase("degradations");
  WriteFileAtomic(out / "report.json", old_report.dump());
  const ProcessResult stale = Process(*root_ / "capture", Config(), out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(calibrations, 2);
  EXPECT_EQ(resamplings, 3);
  std::map<std::string, bool> stale_reused;
  for (const StageOutcome& s : stale.stages) stale_reused[s.name] = s.reused;
  EXPECT_FALSE(stale_reused["calibrate"]);
  EXPECT_TRUE(stale_reused["resample"]);
  EXPECT_FALSE(stale_reused["report"]);
  EXPECT_EQ(stale.report["calibration"]["degradations"][0]["code"], "nominal_start");

  // A new encode budget redoes encode and report only.
  PipelineConfig c = Config();
  c.budget.value = 0.1;
  const ProcessResult changed = Process(*root_ / "capture", c, out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(calibrations, 2);
  EXPECT_EQ(resamplings, 3);
  std::map<std::string, bool> reused;
  for (const StageOutcome& s : changed.stages) reused[s.name] = s.reused;
  EXPECT_TRUE(reused["calibrate"]);
  EXPECT_TRUE(reused["resample"]);
  EXPECT_TRUE(reused["reference"]);
  EXPECT_FALSE(reused["encode"]);
  EXPECT_FALSE(reused["report"]);

  // A new grid redoes resampling (estimated and reference) but not calibration.
  c.grid = GridShape{{4, 4, 4, 4}};
  Process(*root_ / "capture", c, out, StandIns(&calibrations, &resamplings));
  EXPECT_EQ(calibrations, 2);  // the one above, for the stale record
  EXPECT_EQ(resamplings, 6);
}

TEST_F(Runner, AFailingStageLeavesTheOutputAsItWas) {
  int calibrations = 0, resamplings = 0;
  const fs::path out = *root_ / "out_fail";
  Process(*root_ / "capture", Config(), out, StandIns(&calibrations, &resamplings));
  const auto before = Snapshot(out);
  ProcessOptions failing = StandIns(&calibrations, &resamplings);
  failing.stages.resample = [](const acquisition::CaptureManifest&, const calibration::Calibration&, const Patch&,
                               const resample::ResampleOptions&, const resample::ResampleProgress&)
      -> resample::ResampledLightField { throw Error({.file = "positions/0002/luminance_0.png", .rule = "NaN"}); };
  PipelineConfig c = Config();
  c.seed = 2;  // the resample stage must run again
  EXPECT_THROW(Process(*root_ / "capture", c, out, failing), Error);
  EXPECT_EQ(Snapshot(out), before);
  // No staging directory left beside it.
  for (const auto& e : fs::directory_iterator(*root_)) {
    EXPECT_EQ(e.path().filename().string().find(".nfp-tmp"), std::string::npos) << e.path();
  }
}

// Plots with values gnuplot cannot place: NaN points and points not positive
// on a log axis are left out; a plot with nothing left is an empty frame
// that says so, not a failed report.
TEST(LinePlot, UnplottableValuesAreLeftOutAndAnEmptyPlotSaysSo) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_lineplot_" + std::to_string(::getpid()));
  const double nan = std::nan("");
  LinePlot mixed{.title = "mixed", .xlabel = "x", .ylabel = "y", .log_y = true,
                 .series = {{"finite", {1, 2, 3}, {0.1, nan, 0.3}}, {"nothing", {1, 2}, {nan, -1}}}};
  const std::string svg = LinePlotSvg(mixed, dir, "mixed");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("finite"), std::string::npos);
  EXPECT_EQ(svg.find("nothing"), std::string::npos);  // the empty series has no key entry
  LinePlot none{.title = "none", .xlabel = "x", .ylabel = "y", .series = {{"all NaN", {1, 2}, {nan, nan}}}};
  const std::string empty = LinePlotSvg(none, dir, "none");
  EXPECT_NE(empty.find("<svg"), std::string::npos);
  EXPECT_NE(empty.find("no finite values to plot"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nfp::pipeline
