#include "nfp/pipeline/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "pipeline_config_fuzz.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;

// Parses `text`; on failure returns the error's info, else an empty info.
ErrorInfo ParseError(const std::string& text) {
  try {
    ParsePipelineConfig(text, "test.yaml");
  } catch (const Error& e) {
    return e.info();
  }
  return {};
}

const std::string kMinimal = "format_version: 1\ngrid: {u: 8, v: 8, kappa: 16, lambda: 16}\n";

TEST(Config, PresetsParseAndDiffer) {
  const PipelineConfig fast = LoadPipelineConfig(fs::path(NFP_CONFIGS_DIR) / "fast.yaml");
  const PipelineConfig balanced = LoadPipelineConfig(fs::path(NFP_CONFIGS_DIR) / "balanced.yaml");
  const PipelineConfig accurate = LoadPipelineConfig(fs::path(NFP_CONFIGS_DIR) / "accurate.yaml");
  EXPECT_EQ(fast.name, "fast");
  EXPECT_EQ(balanced.name, "balanced");
  EXPECT_EQ(accurate.name, "accurate");
  EXPECT_LT(fast.grid.samples(), balanced.grid.samples());
  EXPECT_LT(balanced.grid.samples(), accurate.grid.samples());
  EXPECT_EQ(balanced.budget.kind, BudgetChoice::Kind::kAuto);
  EXPECT_FALSE(balanced.lens.has_value());
  ASSERT_TRUE(fast.lens.has_value());
  EXPECT_EQ(*fast.lens, calibration::LensModel::kK1K2P);
  EXPECT_NE(fast.SectionJson("resample"), balanced.SectionJson("resample"));
  EXPECT_EQ(balanced.method, resample::Method::kDepthInterpolation);
  EXPECT_EQ(balanced.MakeResampleOptions().depth_max_m, 0.0);  // the range from the images
}

TEST(Config, DepthKeysReachTheResampleOptions) {
  const PipelineConfig c = ParsePipelineConfig(
      kMinimal + "resample: {method: depth, spatial_subsamples: 4, grazing_subsamples: 4, depth_max_m: 0.12, depth_layers: 20, depth_layer_px: 1, depth_cameras: 6}\n",
      "d.yaml");
  const resample::ResampleOptions o = c.MakeResampleOptions();
  EXPECT_EQ(o.method, resample::Method::kDepthInterpolation);
  EXPECT_EQ(o.spatial_subsamples_per_axis, 4);
  EXPECT_EQ(o.grazing_subsamples_per_axis, 4);
  EXPECT_EQ(ParsePipelineConfig(kMinimal, "m.yaml").MakeResampleOptions().grazing_subsamples_per_axis,
            resample::kDefaultGrazingSubsamples);
  EXPECT_EQ(c.SectionJson("resample")["grazing_subsamples"], 4);  // in the stage's cache key
  EXPECT_DOUBLE_EQ(o.depth_max_m, 0.12);
  EXPECT_EQ(o.depth_max_layers, 20);
  EXPECT_EQ(o.depth_layer_parallax_px, 1.0);
  EXPECT_EQ(ParsePipelineConfig(kMinimal, "m.yaml").MakeResampleOptions().depth_layer_parallax_px, resample::kDefaultLayerParallaxPx);
  EXPECT_EQ(o.depth_sweep_cameras, 6);
  EXPECT_EQ(ParsePipelineConfig(kMinimal, "m.yaml").MakeResampleOptions().depth_sweep_cameras, 0);  // automatic
  EXPECT_NO_THROW(o.Validate());
  EXPECT_EQ(c.SectionJson("resample")["depth_max_m"], 0.12);
  EXPECT_EQ(ParseError(kMinimal + "resample: {depth_max_m: -1}\n").field, "resample.depth_max_m");
  EXPECT_EQ(ParseError(kMinimal + "resample: {depth_layers: 1}\n").field, "resample.depth_layers");
  EXPECT_EQ(ParseError(kMinimal + "resample: {depth_layer_px: 0}\n").field, "resample.depth_layer_px");
  EXPECT_EQ(ParseError(kMinimal + "resample: {depth_layer_px: 5}\n").field, "resample.depth_layer_px");
  EXPECT_EQ(ParseError(kMinimal + "resample: {depth_cameras: 2}\n").field, "resample.depth_cameras");
  EXPECT_EQ(ParseError(kMinimal + "resample: {depth_cameras: 9}\n").field, "resample.depth_cameras");
  EXPECT_EQ(ParseError(kMinimal + "resample: {spatial_subsamples: 9}\n").field, "resample.spatial_subsamples");
  EXPECT_EQ(ParseError(kMinimal + "resample: {grazing_subsamples: 0}\n").field, "resample.grazing_subsamples");
  EXPECT_EQ(ParseError(kMinimal + "resample: {subsamples: 9}\n").field, "resample.subsamples");
}

TEST(Config, GridAutoAndItsCap) {
  const PipelineConfig c = ParsePipelineConfig("format_version: 1\ngrid: auto\ngrid_max_cells: 65536\n", "a.yaml");
  EXPECT_TRUE(c.grid_auto);
  EXPECT_EQ(c.grid_max_cells, 65536);
  EXPECT_EQ(c.SectionJson("resample")["grid_auto"], true);
  EXPECT_EQ(ParsePipelineConfig("format_version: 1\ngrid: auto\n", "a.yaml").grid_max_cells, int64_t{1} << 18);
  EXPECT_FALSE(ParsePipelineConfig(kMinimal, "m.yaml").grid_auto);
  const ErrorInfo bad = ParseError("format_version: 1\ngrid: fine\n");
  EXPECT_EQ(bad.field, "grid");
  EXPECT_NE(bad.rule.find("or auto"), std::string::npos) << bad.rule;
  EXPECT_EQ(ParseError(kMinimal + "grid_max_cells: 4096\n").field, "grid_max_cells");  // without auto
  EXPECT_EQ(ParseError("format_version: 1\ngrid: auto\ngrid_max_cells: 10\n").field, "grid_max_cells");
}

TEST(Config, ExportKeys) {
  const PipelineConfig c = ParsePipelineConfig(
      kMinimal + "export: {ies: true, ldt: false, ies_version: 2002, angles: [10, 5], symmetry: none}\n", "e.yaml");
  EXPECT_TRUE(c.export_ies);
  EXPECT_FALSE(c.export_ldt);
  EXPECT_EQ(c.ies_version, 2002);
  EXPECT_EQ(c.export_c_step_deg, 10);
  EXPECT_EQ(c.export_gamma_step_deg, 5);
  EXPECT_EQ(c.export_symmetry, "none");
  EXPECT_EQ(c.SectionJson("export")["angles"], nlohmann::json({10.0, 5.0}));
  EXPECT_FALSE(ParsePipelineConfig(kMinimal, "m.yaml").export_ies);  // off unless asked (the presets ask)
  EXPECT_TRUE(ParsePipelineConfig(ReadFile(fs::path(NFP_CONFIGS_DIR) / "balanced.yaml", 1 << 20), "b.yaml").export_ies);
  EXPECT_EQ(ParseError(kMinimal + "export: {angles: [7, 2.5]}\n").field, "export.angles");  // 7 does not divide 90
  EXPECT_EQ(ParseError(kMinimal + "export: {ies_version: 2010}\n").field, "export.ies_version");
  EXPECT_EQ(ParseError(kMinimal + "export: {symmetry: mirror}\n").field, "export.symmetry");
  // The ray file: off unless asked, in the presets too (28 MB a file).
  const PipelineConfig rays = ParsePipelineConfig(kMinimal + "export: {tm25: true, tm25_rays: 20000}\n", "r.yaml");
  EXPECT_TRUE(rays.export_tm25);
  EXPECT_EQ(rays.export_tm25_rays, 20000);
  EXPECT_EQ(rays.SectionJson("export")["tm25_rays"], 20000);
  EXPECT_FALSE(ParsePipelineConfig(kMinimal, "m.yaml").export_tm25);
  for (const char* preset : {"fast.yaml", "balanced.yaml", "accurate.yaml"})
    EXPECT_FALSE(ParsePipelineConfig(ReadFile(fs::path(NFP_CONFIGS_DIR) / preset, 1 << 20), preset).export_tm25) << preset;
  EXPECT_EQ(ParseError(kMinimal + "export: {tm25_rays: 0}\n").field, "export.tm25_rays");
  EXPECT_EQ(ParseError(kMinimal + "export: {tm25_rays: 2000000000}\n").field, "export.tm25_rays");
  EXPECT_EQ(ParseError(kMinimal + "export: {tm25: maybe}\n").field, "export.tm25");
}

TEST(Config, DefaultsFromAMinimalFile) {
  const PipelineConfig c = ParsePipelineConfig(kMinimal, "min.yaml");
  EXPECT_EQ(c.grid, (GridShape{{8, 8, 16, 16}}));
  EXPECT_TRUE(c.patches.empty());
  EXPECT_EQ(c.method, resample::Method::kDirectionInterpolation);
  EXPECT_EQ(c.budget.kind, BudgetChoice::Kind::kAuto);
  EXPECT_DOUBLE_EQ(c.budget.auto_total_increase, 0.05);
}

TEST(Config, UnknownKeyNamedWithLineAndColumn) {
  const ErrorInfo e = ParseError(kMinimal + "resample:\n  method: nearest\n  subsampels: 2\n");
  EXPECT_EQ(e.file, "test.yaml");
  EXPECT_EQ(e.line, 5);
  EXPECT_EQ(e.column, 3);
  EXPECT_EQ(e.field, "resample.subsampels");
  EXPECT_EQ(e.rule, "unknown key");
}

TEST(Config, BadValuesNamed) {
  EXPECT_EQ(ParseError("format_version: 1\ngrid: {u: 12, v: 8, kappa: 16, lambda: 16}\n").field, "grid.u");
  EXPECT_EQ(ParseError(kMinimal + "encode: {budget: bytes}\n").field, "encode.budget_value");
  EXPECT_EQ(ParseError(kMinimal + "encode: {budget: relative_rms, budget_value: 1.5}\n").field,
            "encode.budget_value");
  EXPECT_EQ(ParseError(kMinimal + "encode: {budget: count, budget_value: 2.5}\n").field, "encode.budget_value");
  EXPECT_EQ(ParseError(kMinimal + "calibrate: {lens: fisheye}\n").field, "calibrate.lens");
  EXPECT_EQ(ParseError(kMinimal + "resample: {method: cubic}\n").field, "resample.method");
  EXPECT_EQ(ParseError(kMinimal + "report: {rate_distortion: [0.1, .nan]}\n").field, "report.rate_distortion[1]");
  EXPECT_EQ(ParseError(kMinimal + "report: {rate_distortion: [0.1, 1.5]}\n").field, "report.rate_distortion");
  EXPECT_EQ(ParseError("format_version: 2\n" + kMinimal.substr(18)).field, "format_version");
  EXPECT_EQ(ParseError("format_version: 1\n").field, "grid");
}

// Comments, spacing and key order are not content: the hashed sections agree.
TEST(Config, SectionsAreCanonical) {
  const PipelineConfig a = ParsePipelineConfig(kMinimal + "encode: {budget: rms, budget_value: 2}\n", "a.yaml");
  const PipelineConfig b = ParsePipelineConfig(
      "# a comment\ngrid:\n  lambda: 16\n  kappa: 16\n  v: 8\n  u: 8\nformat_version: 1\n"
      "encode:\n  budget_value: 2.0   # the same number\n  budget: rms\n",
      "b.yaml");
  for (const char* stage : {"calibrate", "resample", "encode", "report"}) {
    EXPECT_EQ(a.SectionJson(stage).dump(), b.SectionJson(stage).dump()) << stage;
  }
  const PipelineConfig c = ParsePipelineConfig(kMinimal + "encode: {budget: rms, budget_value: 3}\n", "c.yaml");
  EXPECT_NE(a.SectionJson("encode"), c.SectionJson("encode"));
  EXPECT_EQ(a.SectionJson("resample"), c.SectionJson("resample"));
}

TEST(Config, BudgetSpecs) {
  EXPECT_EQ(ParseBudgetSpec("auto").kind, BudgetChoice::Kind::kAuto);
  EXPECT_EQ(ParseBudgetSpec("lossless").kind, BudgetChoice::Kind::kLossless);
  const BudgetChoice r = ParseBudgetSpec("relative_rms:0.05");
  EXPECT_EQ(r.kind, BudgetChoice::Kind::kRelativeRms);
  EXPECT_DOUBLE_EQ(r.value, 0.05);
  EXPECT_EQ(ParseBudgetSpec("bytes:20000").value, 20000);
  for (const char* bad : {"", "relative", "auto:1", "rms", "rms:", "rms:x", "rms:-1", "bytes:1.5", "relative_rms:2"}) {
    EXPECT_THROW(ParseBudgetSpec(bad), Error) << bad;
  }
}

TEST(Config, FindConfigFile) {
  EXPECT_EQ(FindConfigFile("fast", NFP_CONFIGS_DIR).filename(), "fast.yaml");
  EXPECT_THROW(FindConfigFile("nonesuch", NFP_CONFIGS_DIR), Error);
}

// The fuzzer's seeds must parse (a seed the reader refuses only tests the
// refusal), and every input it once crashed on (fuzz/regressions_pipeline_config/,
// committed with the fix) must now parse or be an nfp::Error, never another
// exception or a broken promise (the harness's own checks, pipeline_config_fuzz.h).
TEST(ConfigFuzz, SeedsParseAndRegressionsParseOrThrow) {
  constexpr uint64_t kMaxFile = 4 << 20;  // io::kMaxYamlBytes
  int seeds = 0, regressions = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "corpus_pipeline_config")) {
    SCOPED_TRACE(entry.path().string());
    EXPECT_TRUE(fuzz::FuzzPipelineConfig(ReadFile(entry.path(), kMaxFile)));
    ++seeds;
  }
  for (const auto& entry : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "regressions_pipeline_config")) {
    if (entry.path().filename() == ".gitkeep") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(fuzz::FuzzPipelineConfig(ReadFile(entry.path(), kMaxFile)));
    ++regressions;
  }
  EXPECT_EQ(seeds, 3);  // fast, balanced, accurate
  RecordProperty("regressions", regressions);
}

}  // namespace
}  // namespace nfp::pipeline
