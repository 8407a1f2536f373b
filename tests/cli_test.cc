// End-to-end tests of the nfp command-line tool: real files, real processes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/file_io.h"
#include "nfp/core/synthetic.h"
#include "nfp/io/image.h"
#include "nfp/io/npy.h"
#include "nfp/test_support/run_command.h"
#include "nfp/test_support/rig_text.h"

namespace nfp {
namespace {

namespace fs = std::filesystem;

using Result = test_support::CommandResult;

// Runs nfp with `args`; its stderr goes to `stderr_file` when one is given.
Result Nfp(const std::string& args, const std::string& stderr_file = "") {
  return test_support::RunCommand(NFP_BINARY, args, stderr_file);
}

// The default rig made small for a test: `positions` gantry positions,
// `views` intrinsics views, the camera shrunk by `shrink`, and the exposure
// bracket `bracket` (the default's two or three longest).
std::string SmallDefaultRig(int positions, int views, int shrink, const std::string& bracket) {
  std::string rig = ReadFile(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml", 1 << 20);
  rig = test_support::Replace(rig, "count: 80", "count: " + std::to_string(positions));
  rig = test_support::Replace(rig, "views: 12", "views: " + std::to_string(views));
  rig = test_support::ShrinkDefaultCamera(rig, shrink);
  return test_support::Replace(rig, "luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: " + bracket);
}

class Cli : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nfp_cli_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    field_ = BaffledLampLightField(GridShape{{8, 8, 16, 16}}, 3);
    io::WriteLightFieldNpy(dir_ / "in.npy", field_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  LightField field_;
};

TEST_F(Cli, EncodeInfoDecodeEvalSliceRoundTrip) {
  Result r = Nfp("encode " + Path("in.npy") + " -o " + Path("a.wlf") + " --rel-rms 0.05 --quant-auto --patch-size 0.6 0.3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("relative"), std::string::npos);

  r = Nfp("info " + Path("a.wlf") + " --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json info = nlohmann::json::parse(r.output);
  EXPECT_LE(info["predicted_relative_rms"].get<double>(), 0.05);
  EXPECT_EQ(info["bytes"].get<uint64_t>(), fs::file_size(Path("a.wlf")));
  EXPECT_EQ(info["grid"]["nk"].get<int>(), 16);
  EXPECT_NEAR(info["patch"]["width_m"].get<double>(), 0.6, 1e-12);

  r = Nfp("decode " + Path("a.wlf") + " -o " + Path("out.npy"));
  ASSERT_EQ(r.status, 0) << r.output;
  const LightField decoded = io::ReadLightFieldNpy(Path("out.npy"));
  const double measured = RmsDifference(field_, decoded);
  // The file's exact error account against a real decode (equation 5).
  EXPECT_NEAR(measured, info["predicted_rms"].get<double>(), 1e-4 * measured + 1e-6 * field_.Rms());

  // eval at cell centres equals the decoded cells.
  std::vector<float> points = {0.5f / 8, 1.5f / 8, 3.5f / 16, 7.5f / 16, 6.5f / 8, 0.5f / 8, 12.5f / 16, 2.5f / 16};
  io::WriteNpy(Path("p.npy"), std::vector<int64_t>{2, 4}, points);
  r = Nfp("eval " + Path("a.wlf") + " --points " + Path("p.npy") + " -o " + Path("v.npy"));
  ASSERT_EQ(r.status, 0) << r.output;
  const io::NpyArray values = io::ReadNpy(Path("v.npy"));
  ASSERT_EQ(values.shape, (std::vector<int64_t>{2, 3}));
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(values.data[c], decoded.at(0, 1, 3, 7, c), 1e-3);
    EXPECT_NEAR(values.data[3 + c], decoded.at(6, 0, 12, 2, c), 1e-3);
  }

  r = Nfp("slice " + Path("a.wlf") + " --kappa 0.5 --lambda 0.5 -o " + Path("s.png"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(Path("s.png")));
  r = Nfp("slice " + Path("a.wlf") + " --u 0.5 --v 0.5 --level 2 -o " + Path("s.exr"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("4x4"), std::string::npos) << r.output;
}

TEST_F(Cli, ByteBudgetIsRespected) {
  const Result r = Nfp("encode " + Path("in.npy") + " -o " + Path("b.wlf") + " --bytes 3000 --quant-bits 10");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LE(fs::file_size(Path("b.wlf")), 3000u);
}

TEST_F(Cli, BadInputIsOneClearMessageAndLeavesOutputsAlone) {
  WriteFileAtomic(Path("keep.wlf"), std::string("old contents"));
  // A missing input.
  Result r = Nfp("encode " + Path("missing.npy") + " -o " + Path("keep.wlf"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing.npy"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(Path("keep.wlf"), 100), "old contents");
  // A corrupt .wlf names the file.
  r = Nfp("info " + Path("keep.wlf"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("keep.wlf"), std::string::npos) << r.output;
  // NaN in the input names the sample.
  LightField bad = field_;
  bad.at(1, 2, 3, 4, 1) = std::nanf("");
  io::WriteLightFieldNpy(Path("nan.npy"), bad);
  r = Nfp("encode " + Path("nan.npy") + " -o " + Path("keep.wlf"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("NaN"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(Path("keep.wlf"), 100), "old contents");
  // Two budgets at once is a usage error.
  r = Nfp("encode " + Path("in.npy") + " -o " + Path("c.wlf") + " --rms 1 --keep 5");
  EXPECT_NE(r.status, 0);
  EXPECT_FALSE(fs::exists(Path("c.wlf")));
  // Points outside [0, 1] name the row.
  Nfp("encode " + Path("in.npy") + " -o " + Path("d.wlf"));
  io::WriteNpy(Path("p.npy"), std::vector<int64_t>{2, 4}, std::vector<float>{0, 0, 0, 0, 0.5f, 1.5f, 0, 0});
  r = Nfp("eval " + Path("d.wlf") + " --points " + Path("p.npy") + " -o " + Path("v.npy"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("row 1, column 1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("v.npy")));
}

TEST_F(Cli, ExportAndIlluminanceWriteTheirFilesOrNothing) {
  ASSERT_EQ(Nfp("encode " + Path("in.npy") + " -o " + Path("l.wlf") + " --patch-size 0.6 0.3").status, 0);
  // The patch faces +z: gamma is measured from +z.
  Result r = Nfp("export " + Path("l.wlf") + " --ies " + Path("l.ies") + " --ldt " + Path("l.ldt") +
                 " --nadir 0,0,1 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(r.output);
  // The table's flux against the .wlf's: the table's bilinear interpolation
  // and quadrature (docs/photometry.md); measured +0.41 % on this
  // 16^2-direction field, held to 1 %.
  RecordProperty("table_over_wlf_flux", std::to_string(s["table_flux_lm"].get<double>() / s["wlf_flux_lm"].get<double>()));
  EXPECT_NEAR(s["table_flux_lm"].get<double>(), s["wlf_flux_lm"].get<double>(), 0.01 * s["wlf_flux_lm"].get<double>());
  EXPECT_EQ(ReadFile(Path("l.ies"), 1 << 20).substr(0, 16), "IES:LM-63-2019\r\n");
  EXPECT_TRUE(fs::exists(Path("l.ldt")));
  // A bad option is named and nothing is written.
  r = Nfp("export " + Path("l.wlf") + " --ies " + Path("m.ies") + " --angles 7,2.5");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--angles"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("m.ies")));
  // A TM-25 ray file alone; an absurd ray count is named and nothing is written.
  r = Nfp("export " + Path("l.wlf") + " --tm25 " + Path("l.ray") + " --rays 5000 --seed 2 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json t = nlohmann::json::parse(r.output)["tm25"];
  EXPECT_EQ(t["rays"].get<int>(), 5000);
  EXPECT_EQ(fs::file_size(Path("l.ray")), t["bytes"].get<uint64_t>());
  EXPECT_EQ(ReadFile(Path("l.ray"), 1 << 20).substr(0, 4), "TM25");
  for (const char* rays : {"0", "2000000000"}) {
    r = Nfp("export " + Path("l.wlf") + " --tm25 " + Path("n.ray") + " --rays " + rays);
    EXPECT_EQ(r.status, 1) << rays;
    EXPECT_NE(r.output.find("--rays"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(Path("n.ray")));
  }
  r = Nfp("export " + Path("l.wlf"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--ies/--ldt/--tm25"), std::string::npos) << r.output;
  // The Zemax binary source file beside the TM-25 file: the same 5000 rays.
  r = Nfp("export " + Path("l.wlf") + " --tm25 " + Path("z.ray") + " --zemax-ray " + Path("z.dat") +
          " --rays 5000 --seed 2 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(r.output)["zemax"]["bytes"].get<uint64_t>(), 208u + 5000 * 28);
  EXPECT_EQ(fs::file_size(Path("z.dat")), 208u + 5000 * 28);
  // Same seed, same rays: the TM-25 files differ only in their creation time.
  EXPECT_EQ(ReadFile(Path("z.ray"), 1 << 20).substr(36288), ReadFile(Path("l.ray"), 1 << 20).substr(36288));
  // The far field of both ray files against the .wlf's table.
  r = Nfp("export " + Path("l.wlf") + " --nadir 0,0,1 --compare-rays " + Path("z.ray") + " --compare-rays " +
          Path("z.dat") + " --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json far = nlohmann::json::parse(r.output)["far_field"]["rays"];
  ASSERT_EQ(far.size(), 2u);
  EXPECT_EQ(far[0]["format"], "TM-25");
  EXPECT_EQ(far[1]["format"], "Zemax");
  EXPECT_EQ(far[0]["wlf_relative_difference_rms"], far[1]["wlf_relative_difference_rms"]);
  // This field's patch is not the lamp's: the lamp sends no light through
  // it, which is named before the IES file is written (the comparison with
  // a scene's own patches is in docs/photometry.md's generated table).
  r = Nfp("export " + Path("l.wlf") + " --nadir 0,0,1 --ies " + Path("y.ies") + " --compare-rays " + Path("z.dat") +
          " --truth-scene lamp --truth-angles 45,30 --truth-strata 4 --threads 2");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--truth-scene = lamp: the scene sends no light"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("y.ies")));
  // Bad options are named and nothing is written.
  const std::pair<std::string, std::string> bad[] = {
      {" --tm25 " + Path("y.ray") + " --zemax-ray " + Path("y.ray"), "--zemax-ray"},
      {" --ies " + Path("y.ies") + " --truth-scene lamp", "--truth-scene"},
      {" --ies " + Path("y.ies") + " --compare-rays " + Path("z.dat") + " --truth-scene lamp --truth-angles 7,5",
       "--truth-angles"},
      {" --ies " + Path("y.ies") + " --compare-rays " + Path("z.dat") + " --truth-scene no_such_scene", "--truth-scene"},
      {" --ies " + Path("y.ies") + " --compare-rays " + Path("missing.dat"), "missing.dat"},
      {" --ies " + Path("y.ies") + " --compare-rays " + Path("l.ies"), "file type"},
      {" --zemax-ray " + Path("y.dat") + " --rays 0", "--rays"},
      {" --ies " + Path("y.ies") + " --zemax-ray " + Path("no_dir/y.dat"), "--zemax-ray"},
  };
  for (const auto& [options, named] : bad) {
    r = Nfp("export " + Path("l.wlf") + options);
    EXPECT_EQ(r.status, 1) << options;
    EXPECT_NE(r.output.find(named), std::string::npos) << options << ": " << r.output;
    for (const char* file : {"y.ray", "y.ies", "y.dat"}) EXPECT_FALSE(fs::exists(Path(file))) << options;
  }

  r = Nfp("illuminance " + Path("l.wlf") + " --plane -1,-1,1,1,0,0,0,1,0 --size 2.6x2.3 --resolution 8x4 -o " +
          Path("e.csv") + " --ies " + Path("l.ies") + " --tm25 " + Path("l.ray") + " --json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(r.output)["receivers"].get<int>(), 32);
  EXPECT_EQ(nlohmann::json::parse(r.output)["tm25"][0]["rays"].get<int>(), 5000);
  // The Zemax file bins to the same illuminance as the TM-25 file of the same rays.
  r = Nfp("illuminance " + Path("l.wlf") + " --plane -1,-1,1,1,0,0,0,1,0 --size 2.6x2.3 --resolution 8x4 --tm25 " +
          Path("z.ray") + " --tm25 " + Path("z.dat") + " --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json binned = nlohmann::json::parse(r.output)["tm25"];
  EXPECT_EQ(binned[1]["format"], "Zemax");
  EXPECT_EQ(binned[0]["mean_lx"], binned[1]["mean_lx"]);
  const std::string csv = ReadFile(Path("e.csv"), 1 << 20);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 33);
  r = Nfp("illuminance " + Path("l.wlf") + " --plane 0,0,1,1,0,0,1,0,0 -o " + Path("f.csv"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--plane"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("f.csv")));
}

TEST_F(Cli, SimulateRejectsABadRigFileByLineAndCreatesNothing) {
  WriteFileAtomic(Path("bad_rig.yaml"), std::string("format_version: 1\nname: x\nseed: 1\ngantry: {arm_length_m: .nan}\n"));
  const Result r = Nfp("simulate --rig " + Path("bad_rig.yaml") + " --scene lamp -o " + Path("cap"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad_rig.yaml:4:24: gantry.arm_length_m"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("cap")));
  const Result scene = Nfp("simulate --scene no_such_scene -o " + Path("cap"));
  EXPECT_EQ(scene.status, 1);
  EXPECT_NE(scene.output.find("no_such_scene"), std::string::npos) << scene.output;
}

// A build-tree nfp finds its presets, scenes and rigs in the source tree from
// any directory (an installed one beside itself: CliInstall in ctest), and
// names a rig that matches no file.
TEST_F(Cli, FindsItsDataByNameFromAnyDirectory) {
  const Result data = test_support::RunCommand("cd " + dir_.string() + " && " NFP_BINARY, "data");
  ASSERT_EQ(data.status, 0) << data.output;
  const std::string source = fs::path(NFP_SIM_RIGS_DIR).parent_path().string();
  EXPECT_NE(data.output.find("data     " + source + "\n"), std::string::npos) << data.output;
  EXPECT_NE(data.output.find("presets  accurate balanced fast\n"), std::string::npos) << data.output;
  EXPECT_NE(data.output.find("scenes   lamp room spheres\n"), std::string::npos) << data.output;
  EXPECT_NE(data.output.find("rigs     default\n"), std::string::npos) << data.output;
  const Result rig = Nfp("simulate --rig no_such_rig --scene lamp -o " + Path("cap"));
  EXPECT_EQ(rig.status, 1);
  EXPECT_NE(rig.output.find("--rig"), std::string::npos) << rig.output;
  EXPECT_NE(rig.output.find("no_such_rig"), std::string::npos) << rig.output;
  EXPECT_FALSE(fs::exists(Path("cap")));
}

TEST_F(Cli, ResampleWritesTheLightFieldItsVarianceAndCoverage) {
  // The default rig shrunk to 6 positions at 160 x 120 with one exposure.
  std::string rig = ReadFile(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml", 1 << 20);
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"count: 80", "count: 6"}, {"views: 12", "views: 1"}, {"width_px: 640", "width_px: 160"},
           {"height_px: 480", "height_px: 120"}, {"fx: 700", "fx: 175"}, {"fy: 700", "fy: 175"},
           {"cx: 319.5", "cx: 79.5"}, {"cy: 239.5", "cy: 59.5"},
           {"luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.004]"}}) {
    const size_t at = rig.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    rig.replace(at, from.size(), to);
  }
  WriteFileAtomic(Path("rig.yaml"), rig);
  ASSERT_EQ(Nfp("simulate --rig " + Path("rig.yaml") + " --scene lamp --truth-size 4 --truth-first-samples 2 --truth-noise 0 -o " +
                Path("cap")).status,
            0);
  for (const std::string calibration : {"truth", "nominal"}) {
    const Result r = Nfp("resample " + Path("cap") + " --calibration " + calibration + " --grid 4,4,8,8 --method splat -o " +
                         Path("lf_" + calibration + ".npy") + " --json " + Path("s.json"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("covered"), std::string::npos) << r.output;
    for (const std::string suffix : {"", "_variance", "_noise_variance", "_calibration_variance", "_coverage"}) {
      const LightField f = io::ReadLightFieldNpy(Path("lf_" + calibration + suffix + ".npy"));
      EXPECT_EQ(f.shape(), (GridShape{{4, 4, 8, 8}})) << suffix;
    }
    const auto summary = nlohmann::json::parse(ReadFile(Path("s.json"), 1 << 16));
    EXPECT_EQ(summary["positions_used"], 6);
    EXPECT_GT(summary["covered_cells"].get<int64_t>(), 0);
  }
  const Result method = Nfp("resample " + Path("cap") + " --calibration truth --method bogus -o " + Path("x.npy"));
  EXPECT_EQ(method.status, 1);
  EXPECT_NE(method.output.find("nearest, interpolate, splat"), std::string::npos) << method.output;
  const Result grid = Nfp("resample " + Path("cap") + " --calibration truth --grid 3 -o " + Path("x.npy"));
  EXPECT_EQ(grid.status, 1);
  EXPECT_NE(grid.output.find("--grid"), std::string::npos) << grid.output;
  EXPECT_FALSE(fs::exists(Path("x.npy")));
  const Result missing = Nfp("resample " + Path("cap") + " --calibration " + Path("none.yaml") + " -o " + Path("x.npy"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none.yaml"), std::string::npos) << missing.output;
}

// The smallest pipeline configuration that runs every stage.
constexpr const char* kTinyConfig =
    "format_version: 1\nname: tiny\ngrid: {u: 4, v: 4, kappa: 4, lambda: 4}\n"
    "calibrate: {lens: k1k2, rig: free_poses, holdout_folds: 2}\n"
    "resample: {method: nearest, subsamples: 1, calibration_draws: 0}\n"
    "report: {rate_distortion: [0.05, 0.2], held_out_positions: 0, view_size_px: 16}\n";

// nfp check lists every problem of a capture at once and passes only what
// nfp process accepts: a good capture passes; a manifest with three faults
// gets three lines (file:line:column, field, the rule saying what is right);
// a frame that is not an image fails the check and processing alike.
TEST_F(Cli, CheckListsEveryProblemAndAgreesWithProcess) {
  std::string rig = SmallDefaultRig(3, 6, 2, "[0.004, 0.032]");  // 6 views: enough for a usable calibration
  WriteFileAtomic(Path("rig.yaml"), rig);
  ASSERT_EQ(Nfp("simulate --rig " + Path("rig.yaml") + " --scene lamp --no-truth --luminance-subsamples 1 -o " +
                Path("cap")).status,
            0);
  Result r = Nfp("check " + Path("cap"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;

  const std::string good = ReadFile(Path("cap/capture.yaml"), 1 << 20);
  std::string bad = test_support::Replace(good, "bit_depth: 12", "bit_depth: 20");
  bad = test_support::Replace(bad, "positions/0001/luminance_1.png", "positions/0001/luminance_7.png");
  bad = test_support::Replace(bad, "longitude_deg: 0\n", "longitude_deg: 0\n    roll_deg: 3\n");
  WriteFileAtomic(Path("cap/capture.yaml"), bad);
  r = Nfp("check " + Path("cap"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("3 problems"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sensor.bit_depth = 20: must be in [8, 16]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("positions[1].luminance[1].file: no such file"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(".roll_deg: unknown key"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("capture.yaml:"), std::string::npos) << r.output;

  // The manifest is fine again; one frame is not an image.
  WriteFileAtomic(Path("cap/capture.yaml"), good);
  WriteFileAtomic(Path("cap/positions/0002/luminance_0.png"), std::string("not a PNG"));
  r = Nfp("check " + Path("cap"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("1 problem"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("positions/0002/luminance_0.png"), std::string::npos) << r.output;
  WriteFileAtomic(Path("tiny.yaml"), kTinyConfig);
  r = Nfp("process " + Path("cap") + " -c " + Path("tiny.yaml") + " -o " + Path("out") + " -q --threads 1",
          Path("process.stderr"));
  EXPECT_EQ(r.status, 1) << r.output;
  const std::string err = ReadFile(Path("process.stderr"), 1 << 20);
  EXPECT_NE(err.find("positions/0002/luminance_0.png"), std::string::npos) << err;
}

// nfp import on a simulated capture exported to a real rig's generic layout
// (a flat folder of images, a CSV log with columns in mixed case, a header
// that is capture.yaml without its lists): the imported capture is the
// original, frame for frame, and calibrates and resamples to the same bytes.
TEST_F(Cli, ImportOfAnExportedCaptureProcessesToTheSameResult) {
  std::string rig = SmallDefaultRig(4, 6, 2, "[0.004, 0.032]");
  WriteFileAtomic(Path("rig.yaml"), rig);
  ASSERT_EQ(Nfp("simulate --rig " + Path("rig.yaml") + " --scene lamp --no-truth --luminance-subsamples 1 -o " +
                Path("cap")).status,
            0);
  // Export: the generic layout a real rig gives.
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(Path("cap"));
  fs::create_directories(Path("rig_out/images"));
  fs::create_directories(Path("rig_out/intr"));
  std::string csv = "# exported from a simulated capture\nFile, KIND, Position, Azimuth_Deg, ELEVATION_deg, exposure_S\n";
  auto number = [](double x) { return io::YamlNumber(x); };
  for (const acquisition::CapturePosition& p : m.positions) {
    const std::string base = "pos" + std::to_string(p.index);
    const std::string angles = number(p.nominal_angles.longitude_deg) + ", " + number(p.nominal_angles.latitude_deg);
    // Luminance rows first and in descending exposure: the importer orders the bracket.
    for (size_t e = p.luminance.size(); e-- > 0;) {
      const std::string file = base + "_lamp" + std::to_string(e) + ".png";
      fs::copy_file(p.luminance[e].path, Path("rig_out/images/" + file));
      csv += file + ", luminance, " + std::to_string(p.index) + ", " + angles + ", " + number(p.luminance[e].exposure_s) + "\n";
    }
    fs::copy_file(p.target.path, Path("rig_out/images/" + base + "_board.png"));
    csv += base + "_board.png, target, " + std::to_string(p.index) + ", " + angles + ", " + number(p.target.exposure_s) + "\n";
  }
  for (const acquisition::CaptureFrame& f : m.intrinsics) {
    fs::copy_file(f.path, Path("rig_out/intr/" + f.path.filename().string()));
  }
  WriteFileAtomic(Path("rig_out/log.csv"), csv);
  const std::string manifest = ReadFile(Path("cap/capture.yaml"), 1 << 20);
  const std::string without_truth = test_support::Replace(manifest, "simulated: true\n", "");
  WriteFileAtomic(Path("rig_out/header.yaml"), without_truth.substr(0, without_truth.find("intrinsics:")));

  Result r = Nfp("import --images " + Path("rig_out/images") + " --log " + Path("rig_out/log.csv") + " --header " +
                 Path("rig_out/header.yaml") + " --intrinsics " + Path("rig_out/intr") + " --intrinsics-exposure " +
                 number(m.intrinsics[0].exposure_s) + " -o " + Path("imported"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadFile(Path("imported/capture.yaml"), 1 << 20), without_truth);
  EXPECT_EQ(Nfp("check -q " + Path("imported")).status, 0);
  const acquisition::CaptureManifest back = acquisition::ReadCaptureManifest(Path("imported"));
  ASSERT_EQ(back.positions.size(), m.positions.size());
  auto same_samples = [](const fs::path& a, const fs::path& b) {
    return io::ReadPng16(a).samples == io::ReadPng16(b).samples;
  };
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_TRUE(same_samples(m.positions[i].target.path, back.positions[i].target.path)) << i;
    for (size_t e = 0; e < m.positions[i].luminance.size(); ++e) {
      EXPECT_TRUE(same_samples(m.positions[i].luminance[e].path, back.positions[i].luminance[e].path)) << i;
    }
  }
  // Processing: calibration and the resampled light field, byte for byte.
  for (const std::string cap : {"cap", "imported"}) {
    r = Nfp("calibrate " + Path(cap) + " --lens k1k2 --rig free_poses --folds 0 --threads 1 -o " + Path(cap + "_cal.yaml"));
    ASSERT_EQ(r.status, 0) << r.output;
    r = Nfp("resample " + Path(cap) + " --calibration " + Path(cap + "_cal.yaml") +
            " --grid 4,4,8,8 --method splat --threads 1 -o " + Path(cap + "_lf.npy"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  auto without_times = [](std::string text) {  // the ladder's solve times are wall clock
    for (size_t at = text.find("seconds: "); at != std::string::npos; at = text.find("seconds: ", at + 1)) {
      text.erase(at + 9, text.find_first_of(",}\n", at) - (at + 9));
    }
    return text;
  };
  EXPECT_EQ(without_times(ReadFile(Path("cap_cal.yaml"), 1 << 24)),
            without_times(ReadFile(Path("imported_cal.yaml"), 1 << 24)));
  EXPECT_EQ(ReadFile(Path("cap_lf.npy"), 1 << 24), ReadFile(Path("imported_lf.npy"), 1 << 24));

  // A log without the columns names every one that is missing, and nothing is written.
  WriteFileAtomic(Path("rig_out/bad.csv"), std::string("file,kind,exposure_s\na.png,target,0.1\n"));
  r = Nfp("import --images " + Path("rig_out/images") + " --log " + Path("rig_out/bad.csv") + " --header " +
          Path("rig_out/header.yaml") + " -o " + Path("nothing"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad.csv:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing column(s): azimuth_deg, elevation_deg"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("nothing")));
}

// The same round trip with the photometric calibration: dark frames as log
// rows of kind dark in their own folder (--darks), the flat and the
// luminance reference on the command line. The imported capture.yaml is the
// simulator's, photometric section included, and every calibration frame
// is the original.
TEST_F(Cli, ImportOfAPhotometricCaptureKeepsItsCalibrationFrames) {
  std::string rig = SmallDefaultRig(2, 1, 4, "[0.004, 0.032]");
  rig = test_support::Replace(
      rig, "exposures:",
      "defects: {dark_current_e_per_s: 2000, offset_fpn_dn: 3, prnu_rel: 0.01}\n"
      "calibration_frames: {darks_per_exposure: 2, flat: {luminance_cd_m2: 1000, exposure_s: 0.03, frames_averaged: 4},"
      " reference: {luminance_cd_m2: 500, uncertainty_rel: 0.01, exposure_s: 0.03, size_px: 12}}\nexposures:");
  WriteFileAtomic(Path("rig.yaml"), rig);
  ASSERT_EQ(Nfp("simulate --rig " + Path("rig.yaml") + " --scene lamp --no-truth --luminance-subsamples 1 -o " +
                Path("cap")).status,
            0);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(Path("cap"));
  ASSERT_EQ(m.format_version, 2);
  ASSERT_EQ(m.photometric.darks.size(), 4u);
  ASSERT_TRUE(m.photometric.flat && m.photometric.reference);
  fs::create_directories(Path("lab/images"));
  fs::create_directories(Path("lab/darks"));
  auto number = [](double x) { return io::YamlNumber(x); };
  std::string csv = "file,kind,azimuth_deg,elevation_deg,exposure_s\n";
  for (const acquisition::CapturePosition& p : m.positions) {
    const std::string base = "pos" + std::to_string(p.index);
    const std::string angles = number(p.nominal_angles.longitude_deg) + "," + number(p.nominal_angles.latitude_deg);
    fs::copy_file(p.target.path, Path("lab/images/" + base + "_board.png"));
    csv += base + "_board.png,target," + angles + "," + number(p.target.exposure_s) + "\n";
    for (size_t e = 0; e < p.luminance.size(); ++e) {
      const std::string file = base + "_lamp" + std::to_string(e) + ".png";
      fs::copy_file(p.luminance[e].path, Path("lab/images/" + file));
      csv += file + ",luminance," + angles + "," + number(p.luminance[e].exposure_s) + "\n";
    }
  }
  for (size_t i = 0; i < m.photometric.darks.size(); ++i) {
    const std::string file = "capped_" + std::to_string(i) + ".png";
    fs::copy_file(m.photometric.darks[i].path, Path("lab/darks/" + file));
    csv += file + ",dark,0,0," + number(m.photometric.darks[i].exposure_s) + "\n";
  }
  WriteFileAtomic(Path("lab/log.csv"), csv);
  const std::string manifest =
      test_support::Replace(ReadFile(Path("cap/capture.yaml"), 1 << 20), "simulated: true\n", "");
  WriteFileAtomic(Path("lab/header.yaml"), manifest.substr(0, manifest.find("intrinsics:")));
  const acquisition::LuminanceReference& ref = *m.photometric.reference;
  const std::string region = std::to_string(ref.x_px) + "," + std::to_string(ref.y_px) + "," +
                             std::to_string(ref.width_px) + "," + std::to_string(ref.height_px);
  const std::string import = "import --images " + Path("lab/images") + " --log " + Path("lab/log.csv") +
                             " --header " + Path("lab/header.yaml") + " --intrinsics " + Path("cap/intrinsics") +
                             " --intrinsics-exposure " + number(m.intrinsics[0].exposure_s) + " --darks " +
                             Path("lab/darks") + " --flat " + m.photometric.flat->frame.path.string() +
                             " --flat-exposure 0.03 --flat-frames 4 --reference " + ref.frame.path.string() +
                             " --reference-exposure 0.03 --reference-region " + region +
                             " --reference-luminance 500 --reference-uncertainty 0.01 -o ";
  Result r = Nfp(import + Path("imported"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadFile(Path("imported/capture.yaml"), 1 << 20), manifest);
  r = Nfp("check " + Path("imported"));
  EXPECT_EQ(r.status, 0) << r.output;
  const acquisition::CaptureManifest back = acquisition::ReadCaptureManifest(Path("imported"));
  auto same_samples = [](const fs::path& a, const fs::path& b) {
    return io::ReadPng16(a).samples == io::ReadPng16(b).samples;
  };
  ASSERT_EQ(back.photometric.darks.size(), m.photometric.darks.size());
  for (size_t i = 0; i < m.photometric.darks.size(); ++i) {
    EXPECT_TRUE(same_samples(m.photometric.darks[i].path, back.photometric.darks[i].path)) << i;
  }
  EXPECT_TRUE(same_samples(m.photometric.flat->frame.path, back.photometric.flat->frame.path));
  EXPECT_TRUE(same_samples(ref.frame.path, back.photometric.reference->frame.path));

  // A header still at version 1 is refused, naming the key, and nothing is written.
  WriteFileAtomic(Path("lab/header1.yaml"), test_support::Replace(manifest.substr(0, manifest.find("intrinsics:")),
                                                                   "format_version: 2", "format_version: 1"));
  r = Nfp(test_support::Replace(import, Path("lab/header.yaml"), Path("lab/header1.yaml")) + Path("nothing"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("format_version"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("nothing")));
  // A response curve that is not monotonic is refused at its file and line, and nothing is written.
  WriteFileAtomic(Path("lab/response.csv"), std::string("raw_dn,linear_dn\n0,0\n2000,2100\n3000,2000\n"));
  r = Nfp(import + Path("nothing") + " --response " + Path("lab/response.csv"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find(Path("lab/response.csv") + ":4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("linear_dn"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("nothing")));
  // nfp check finds a luminance exposure no dark serves (darks of one exposure only).
  const std::string one_exposure = test_support::Replace(
      ReadFile(Path("imported/capture.yaml"), 1 << 20), "    - {file: calibration/dark_0000.png, exposure_s: 0.004}\n"
                                                         "    - {file: calibration/dark_0001.png, exposure_s: 0.004}\n",
      "");
  WriteFileAtomic(Path("imported/capture.yaml"), one_exposure);
  r = Nfp("check " + Path("imported"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("photometric.darks"), std::string::npos) << r.output;
}

// nfp simulate --layout generic writes what a real rig leaves (images,
// positions.csv, darks, a flat, a reference, the non-linear sensor's
// response curve as response.csv, header.yaml); nfp import,
// run as the simulator says, rebuilds the capture nfp simulate writes with
// the same rig, manifest and frames byte for byte, and it calibrates and
// resamples to the same bytes.
TEST_F(Cli, SimulateGenericLayoutImportsToTheSameCapture) {
  std::string rig = SmallDefaultRig(4, 6, 2, "[0.004, 0.032]");
  rig = test_support::Replace(
      rig, "exposures:",
      "defects: {dark_current_e_per_s: 2000, offset_fpn_dn: 3, vignetting_v1: -0.1, responsivity_error_rel: 0.05,"
      " nonlinearity: 0.1}\n"
      "calibration_frames: {darks_per_exposure: 2, flat: {luminance_cd_m2: 1000, exposure_s: 0.03},"
      " response_curve: true,"
      " reference: {luminance_cd_m2: 500, uncertainty_rel: 0.01, exposure_s: 0.03, size_px: 16}}\nexposures:");
  WriteFileAtomic(Path("rig.yaml"), rig);
  const std::string simulate = "simulate --rig " + Path("rig.yaml") + " --scene lamp --no-truth --luminance-subsamples 1 ";
  Result r = Nfp(simulate + "-o " + Path("cap"));
  ASSERT_EQ(r.status, 0) << r.output;
  r = Nfp(simulate + "--layout generic -o " + Path("gen"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("import_args.txt"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(Path("gen/positions.csv")));
  EXPECT_FALSE(fs::exists(Path("gen/truth")));
  EXPECT_FALSE(fs::exists(Path(".gen.capture")));  // the intermediate capture is gone
  r = test_support::RunCommand("cd " + Path("gen") + " && " + std::string(NFP_BINARY),
                               "import $(cat import_args.txt) -o " + Path("imported"));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string manifest = test_support::Replace(ReadFile(Path("cap/capture.yaml"), 1 << 20), "simulated: true\n", "");
  EXPECT_EQ(ReadFile(Path("imported/capture.yaml"), 1 << 20), manifest);
  const acquisition::CaptureManifest a = acquisition::ReadCaptureManifest(Path("cap"));
  const acquisition::CaptureManifest b = acquisition::ReadCaptureManifest(Path("imported"));
  // The non-linear sensor's response curve went out as response.csv and came back exactly.
  EXPECT_TRUE(fs::exists(Path("gen/response.csv")));
  ASSERT_TRUE(a.photometric.response && b.photometric.response);
  EXPECT_EQ(a.photometric.response->raw_dn, b.photometric.response->raw_dn);
  EXPECT_EQ(a.photometric.response->linear_dn, b.photometric.response->linear_dn);
  std::vector<std::pair<fs::path, fs::path>> frames;
  for (size_t i = 0; i < a.intrinsics.size(); ++i) frames.emplace_back(a.intrinsics[i].path, b.intrinsics[i].path);
  for (size_t i = 0; i < a.positions.size(); ++i) {
    frames.emplace_back(a.positions[i].target.path, b.positions[i].target.path);
    for (size_t e = 0; e < a.positions[i].luminance.size(); ++e) {
      frames.emplace_back(a.positions[i].luminance[e].path, b.positions[i].luminance[e].path);
    }
  }
  for (size_t i = 0; i < a.photometric.darks.size(); ++i) frames.emplace_back(a.photometric.darks[i].path, b.photometric.darks[i].path);
  frames.emplace_back(a.photometric.flat->frame.path, b.photometric.flat->frame.path);
  frames.emplace_back(a.photometric.reference->frame.path, b.photometric.reference->frame.path);
  for (const auto& [from, to] : frames) {
    EXPECT_EQ(io::ReadPng16(from).samples, io::ReadPng16(to).samples) << from << " " << to;
  }
  for (const std::string cap : {"cap", "imported"}) {
    r = Nfp("calibrate " + Path(cap) + " --lens k1k2 --rig free_poses --folds 0 --threads 1 -o " + Path(cap + "_cal.yaml"));
    ASSERT_EQ(r.status, 0) << r.output;
    r = Nfp("resample " + Path(cap) + " --calibration " + Path(cap + "_cal.yaml") +
            " --grid 4,4,8,8 --method splat --threads 1 -o " + Path(cap + "_lf.npy"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  EXPECT_EQ(ReadFile(Path("cap_lf.npy"), 1 << 24), ReadFile(Path("imported_lf.npy"), 1 << 24));
}

// nfp calibrate on folders of real photos (calibration/testdata/, OpenCV's
// own samples): every view used; where the lens ladder stops short of
// OpenCV's default model the summary says so and what that default changes
// in fx, cx, cy; five ChArUco photos from similar directions leave the focal
// length unobservable, which it says instead of writing a calibration.
TEST_F(Cli, CalibrateRealPhotosComparesTheLadderWithOpenCvsDefault) {
  const fs::path photos(NFP_CALIBRATION_TESTDATA_DIR);
  Result r = Nfp("calibrate --images " + (photos / "opencv_left").string() +
                 " --board chessboard:9x6:0.025 --threads 1 -o " + Path("left.yaml"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("views         13 used, 0 dropped"), std::string::npos) << r.output;
  const bool opencv_model = r.output.find("model         k1k2pk3,") != std::string::npos;
  EXPECT_EQ(r.output.find("vs OpenCV     the ladder chose ") != std::string::npos, !opencv_model) << r.output;
  if (!opencv_model) {
    EXPECT_NE(r.output.find("that default would move fx by "), std::string::npos) << r.output;
  }
  EXPECT_TRUE(fs::exists(Path("left.yaml")));
  r = Nfp("calibrate --images " + (photos / "opencv_charuco").string() +
          " --board charuco:5x7:0.04:0.02:DICT_6X6_250 --threads 1 -o " + Path("charuco.yaml"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("views         5 used, 0 dropped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("focal length unobservable"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("charuco.yaml")));
}

// -q means quiet: no log lines and no progress bars on stderr (which is not a
// terminal here, so a bar would be a line every 10 %), the summary still on
// stdout. Without -q the same run does write bars, so the test can fail.
TEST_F(Cli, ProcessQuietWritesNothingOnStderr) {
  std::string rig = SmallDefaultRig(3, 6, 2, "[0.004]");  // 6 views: enough for a usable calibration
  WriteFileAtomic(Path("rig.yaml"), rig);
  ASSERT_EQ(Nfp("simulate --rig " + Path("rig.yaml") + " --scene lamp --truth-size 4 --truth-first-samples 2 --truth-noise 0 "
                "--luminance-subsamples 1 -o " + Path("cap")).status,
            0);
  WriteFileAtomic(Path("tiny.yaml"), kTinyConfig);
  auto process = [&](const std::string& out, const std::string& flags) {
    const Result r = Nfp("process " + Path("cap") + " -c " + Path("tiny.yaml") + " -o " + Path(out) +
                             " --threads 1 " + flags,
                         Path(out + ".stderr"));
    const std::string err = ReadFile(Path(out + ".stderr"), 1 << 20);
    EXPECT_EQ(r.status, 0) << err;
    return std::pair{r.output, err};
  };
  const auto [quiet_out, quiet_err] = process("quiet", "-q");
  EXPECT_EQ(quiet_err, "");
  EXPECT_NE(quiet_out.find("nfp process: " + Path("quiet")), std::string::npos) << quiet_out;
  EXPECT_NE(quiet_out.find("report.html"), std::string::npos) << quiet_out;
  const auto [loud_out, loud_err] = process("loud", "");
  EXPECT_NE(loud_err.find("calibrate: detect [###"), std::string::npos) << loud_err;
  EXPECT_NE(loud_err.find("stage calibrate: running"), std::string::npos) << loud_err;
  EXPECT_NE(loud_out.find("report.html"), std::string::npos) << loud_out;
}

// The whole demo takes minutes (tests/pipeline_e2e_test.cc covers the
// pipeline on small rigs); here only that a bad configuration stops it
// before the simulation starts.
TEST(CliDemo, RejectsAnUnknownConfigurationBeforeSimulating) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_demo_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const Result r = Nfp("demo --config no_such_preset --capture " + (dir / "capture").string() + " -o " +
                       (dir / "out").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("no_such_preset"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "capture"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nfp
