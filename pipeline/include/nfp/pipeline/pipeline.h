// `nfp process`: a capture directory in, a calibrated, resampled, compressed
// light field and a report out.
//
// Stages, in order, each writing into OUT_DIR (stage_cache.h: content-hashed
// reuse, all-or-nothing commit):
//   calibrate  -> calibration.yaml
//   resample   -> lightfield_P.npy, noise_variance_P.npy,
//                 calibration_variance_P.npy, coverage_P.npy (per patch P)
//   encode     -> P.wlf
//   reference  -> reference/lightfield_P_{true,nominal}_calibration.npy
//                 (only where truth/ exists and the error budget is on: the
//                 same resampling with the true and the nominal calibration)
//   report     -> report.json, report.html, figures/*.svg
// plus log.txt (what this run did) and .stages/*.json (the stage records).
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibrate.h"
#include "nfp/pipeline/config.h"
#include "nfp/resample/grid_support.h"
#include "nfp/resample/resample.h"

namespace nfp::pipeline {

// Part of every stage's cache key: bump it when a stage's output changes for
// the same inputs, so that a rerun redoes it instead of reusing a stale one.
// 2: poses predicted for unseen positions, angular triangulation, held-out
// sampling in the predicted budget. 6: the export's ray file and the
// report's polar curves. 7: held-out positions among the cameras in front of
// a patch, the light-weighted spacing ratio, depth fill, balanced's 4^2
// spatial points. 10: the depth range's pilot goes deeper where the scene
// does. 11: depth layers spaced for 75 degrees, six sweep cameras at every
// spacing, the lens ladder's margin sized by the residuals. 12: direction
// cells at grazing angles take sub-samples as their span in angle asks;
// the depth sweep's frames kept as binary16. 13: the held-out check
// resamples only the cells its view reads, uncompressed. 14: where no depth
// layer is photo-consistent, the sweep weighs disagreement against the ray's
// brightest layer too.
inline constexpr const char* kPipelineVersion = "nfp 0.1.0 pipeline 14";

// The libraries a run calls: LibraryStages() gives the real ones
// (calibration::CalibrateCapture, resample::Resample); tests may put in
// their own. Both must be set.
struct StageFunctions {
  std::function<calibration::Calibration(const acquisition::CaptureManifest&, const calibration::DetectOptions&,
                                         const calibration::CalibrateOptions&, calibration::CalibrateSummary*,
                                         const calibration::CalibrateProgress&)>
      calibrate;
  std::function<resample::ResampledLightField(const acquisition::CaptureManifest&, const calibration::Calibration&,
                                              const Patch&, const resample::ResampleOptions&,
                                              const resample::ResampleProgress&)>
      resample;
};

StageFunctions LibraryStages();

// (label, done, total): a long stage's progress, for a progress bar.
using ProcessProgress = std::function<void(const std::string& label, int64_t done, int64_t total)>;

struct ProcessOptions {
  std::optional<BudgetChoice> budget;  // overrides the configuration's encode budget
  StageFunctions stages;  // LibraryStages() for the real ones
  ProcessProgress progress;
  std::function<void(const std::string& line)> console;  // each log line as it happens
};

struct StageOutcome {
  std::string name;
  bool reused = false;
  double seconds = 0;
  std::string key;
};

struct ProcessResult {
  std::filesystem::path out_dir;
  std::vector<StageOutcome> stages;
  nlohmann::json report;  // report.json's content
};

// Runs the pipeline (see the header comment). Throws nfp::Error for a bad
// capture (missing or unreadable frames, a corrupt manifest, NaN pixels), a
// calibration that is not usable, or a failed write; OUT_DIR is then as it
// was before the run.
ProcessResult Process(const std::filesystem::path& capture_dir, const PipelineConfig& config,
                      const std::filesystem::path& out_dir, const ProcessOptions& options = {});

// The one-screen summary of a run, for the terminal.
std::string FormatSummary(const ProcessResult& result);

// The depth sweep's summary as report.json holds it (patches[].resample.depth)
// and `nfp resample --json` writes it; null unless the method was depth.
nlohmann::json DepthSummaryJson(const resample::ResampleSummary& s);

// The grid a capture supports against the one used, as report.json holds it
// (patches[].resample.grid_support) and `nfp resample --json` writes it.
nlohmann::json GridSupportJson(const resample::GridSupport& support, const GridShape& used);
// The same in words: "1.05e+06 pixel rays from 80 cameras 16.0 deg apart, ...".
std::string GridSupportWords(const resample::GridSupport& support);

}  // namespace nfp::pipeline
