// One input of the pipeline configuration fuzzer (pipeline_config_fuzzer.cc),
// shared with the test that replays fuzz/regressions_pipeline_config/
// (pipeline/config_test.cc) so that a regression runs exactly as it crashed.
#pragma once

#include <string>
#include <string_view>

#include "nfp/core/error.h"
#include "nfp/pipeline/config.h"

namespace nfp::fuzz {

// Parses `text` with ParsePipelineConfig. Returns false if it threw nfp::Error
// (bad input, the expected outcome), true if it parsed; then the
// configuration must validate, give its canonical JSON (the stage hashes'
// input) and make every stage's options, none of which may throw.
inline bool FuzzPipelineConfig(std::string_view text) {
  pipeline::PipelineConfig config;
  try {
    config = pipeline::ParsePipelineConfig(std::string(text), "fuzz.yaml");
  } catch (const Error&) {
    return false;
  }
  config.Validate();
  (void)config.ToJson().dump();
  (void)config.MakeDetectOptions();
  (void)config.MakeCalibrateOptions();
  (void)config.MakeResampleOptions();
  return true;
}

}  // namespace nfp::fuzz
