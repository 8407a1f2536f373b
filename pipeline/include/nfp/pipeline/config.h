// The pipeline's configuration: what `nfp process -c CONFIG.yaml` reads.
//
// One YAML file (configs/fast.yaml, balanced.yaml, accurate.yaml are the
// presets; docs/pipeline.md documents every key) read strictly with
// io::YamlMap: unknown keys, wrong types, NaN and out-of-range values are
// nfp::Errors naming the file, line, column and dotted field. Each stage's
// section has a canonical JSON form (SectionJson) that goes into the stage's
// content hash, so comments and key order do not invalidate cached stages
// but any change of value does.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nfp/calibration/calibrate.h"
#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/resample/resample.h"

namespace nfp::pipeline {

inline constexpr int kConfigFormatVersion = 1;

// The codec budget as configured. kAuto picks the RMS from the measurement's
// own uncertainty (AutoCompressionRms in error_budget.h).
struct BudgetChoice {
  enum class Kind { kAuto, kLossless, kRelativeRms, kRms, kBytes, kCount };
  Kind kind = Kind::kAuto;
  double value = 0;                 // fraction, L units, bytes or count; unused for kAuto, kLossless
  double auto_total_increase = 0.05;  // kAuto: compression may raise the total RMS by this fraction
};
// "auto", "lossless", "relative_rms", "rms", "bytes", "count".
const char* BudgetKindName(BudgetChoice::Kind kind);
// A command-line budget: "auto", "lossless" or KIND:VALUE ("relative_rms:0.05",
// "rms:2.5", "bytes:200000", "count:5000"). Throws nfp::Error naming `field`.
BudgetChoice ParseBudgetSpec(const std::string& spec, const std::string& field = "--budget");

struct QuantizationChoice {
  enum class Kind { kNone, kAuto, kBits, kStep };
  Kind kind = Kind::kAuto;
  int bits = 12;              // kBits: per-level bits, 8 to 16
  double step = 0;            // kStep: one uniform step, units of L
  double error_share = 0.25;  // kAuto: share of the squared error budget given to rounding
};

struct PipelineConfig {
  std::string file;   // where it was read from ("" for defaults)
  std::string name;   // the preset's name
  GridShape grid{{16, 16, 16, 16}};
  // grid: auto: the finest grid the capture supports (resample/grid_support.h),
  // halved until it has at most grid_max_cells cells; resolved into `grid`
  // when the resample stage starts.
  bool grid_auto = false;
  int64_t grid_max_cells = int64_t{1} << 18;
  std::vector<std::string> patches;  // empty: every patch in the manifest

  // calibrate
  std::optional<calibration::LensModel> lens;  // nullopt: automatic (the ladder)
  std::optional<calibration::RigModel> rig;    // nullopt: automatic
  int holdout_folds = 5;
  double robust_loss_scale_px = 1.0;
  int min_corners = 12;
  bool refine_corners = true;

  // resample
  resample::Method method = resample::Method::kDirectionInterpolation;
  int subsamples_per_axis = 2;
  int spatial_subsamples_per_axis = 0;  // 0: as subsamples_per_axis
  int grazing_subsamples_per_axis = resample::kDefaultGrazingSubsamples;  // see ResampleOptions
  double depth_max_m = 0;               // method depth: the sweep's range (0: automatic)
  int depth_max_layers = 64;
  double depth_layer_parallax_px = resample::kDefaultLayerParallaxPx;  // method depth: layer spacing (ResampleOptions)
  bool depth_aperture = true;           // method depth: the patch is a housing's opening
  int depth_sweep_cameras = 0;          // method depth: cameras per sweep (0: automatic, ResampleOptions)
  int calibration_draws = 4;
  uint64_t seed = 1;

  // encode
  BudgetChoice budget;
  QuantizationChoice quantization;
  codec::ColourMode colour = codec::ColourMode::kJoint;
  int zstd_level = 19;

  // export: far-field tables beside the .wlf files (photometry/, docs/photometry.md)
  bool export_ies = false;
  bool export_ldt = false;
  int ies_version = 2019;             // 2019 or 2002 (LM-63)
  double export_c_step_deg = 5.0;     // C planes
  double export_gamma_step_deg = 2.5; // gamma angles
  std::string export_symmetry = "auto";
  // A TM-25-13 ray file of the luminaire (photometry/rays.h): off unless
  // asked, since 10^6 rays are 28 MB beside a .wlf of tens of kB.
  bool export_tm25 = false;
  int export_tm25_rays = 1'000'000;   // 1 to 10^9

  // report
  bool error_budget = true;  // compare with truth/ when the capture has it
  std::vector<double> rate_distortion = {0.005, 0.01, 0.02, 0.05, 0.1, 0.2};  // relative RMS budgets
  int held_out_positions = 3;  // leave-one-position-out checks (0: none)
  int view_size_px = 160;      // rendered views in the report, longest side

  int threads = 0;  // 0: all cores

  // The canonical JSON of one section: "calibrate", "resample", "encode",
  // "export" or "report" (the grid and patches belong to "resample").
  nlohmann::json SectionJson(const std::string& stage) const;
  nlohmann::json ToJson() const;  // every section
  // Throws nfp::Error naming the field for values the stages would refuse.
  void Validate() const;

  calibration::DetectOptions MakeDetectOptions() const;
  calibration::CalibrateOptions MakeCalibrateOptions() const;
  resample::ResampleOptions MakeResampleOptions() const;
};

// Reads a configuration file (see the header comment). Throws nfp::Error.
PipelineConfig LoadPipelineConfig(const std::filesystem::path& path);
// As LoadPipelineConfig, from text; `name` stands for the file in errors.
PipelineConfig ParsePipelineConfig(const std::string& text, const std::string& name);

// A preset name ("fast", "balanced", "accurate") or a path: the file to read.
// Names are looked up in ./configs and in `source_configs_dir`.
std::filesystem::path FindConfigFile(const std::string& name_or_path,
                                     const std::filesystem::path& source_configs_dir);

}  // namespace nfp::pipeline
