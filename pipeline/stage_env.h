// What the runner hands every stage unit (calibrate_stage.h, resample_stage.h,
// encode_stage.h, reference_stage.h): the capture, the configuration, the
// directory the stage reads and writes, and where its log lines and progress
// go. Each unit has the same shape (docs/pipeline.md, "Stages and outputs"):
// a key (its inputs, its configuration section, the key before it), a Run that
// writes its outputs and returns their names and its summary, and a Load that
// reads a reused stage's outputs back. The runner sequences, caches and swaps;
// the units know nothing of the cache. Internal to the pipeline library.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/pipeline/config.h"
#include "nfp/pipeline/pipeline.h"

namespace nfp::pipeline::internal {

struct StageEnv {
  const acquisition::CaptureManifest& manifest;
  const PipelineConfig& config;
  std::filesystem::path dir;                    // the staging directory (Workspace::dir)
  std::function<void(const std::string&)> log;  // one line of log.txt
  ProcessProgress progress;                     // may be empty

  void Progress(const std::string& label, int64_t done, int64_t total) const {
    if (progress) progress(label, done, total);
  }
};

// A stage's record beside its outputs: what .stages/STAGE.json keeps.
struct StageRun {
  std::vector<std::string> outputs;  // file names under dir
  nlohmann::json summary = nlohmann::json::object();
};

}  // namespace nfp::pipeline::internal
