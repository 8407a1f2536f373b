// The encode stage's far-field products (docs/pipeline.md, `export:`;
// docs/photometry.md): the luminaire's IES LM-63 and EULUMDAT tables and its
// TM-25 ray file beside the .wlf files, as `nfp export` writes them, and the
// summary report.json's photometry holds (the table's flux and peak, the
// polar curves, near-field against far-field illuminance). Internal to the
// pipeline library.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nfp/pipeline/config.h"
#include "pipeline/report_build.h"

namespace nfp::pipeline::internal {

struct FarFieldInputs {
  const PipelineConfig& config;
  const std::vector<PatchData>& patches;  // their compressed fields, each in its own frame
  std::filesystem::path dir;              // receives the files
  bool simulated = false;                 // the capture has truth/: said in the files' headers
  std::function<void(const std::string&)> log;
};

// Writes the files the configuration asks for into `dir` and appends their
// names to `outputs`; returns report.json's photometry, or null when the
// configuration asks for none.
nlohmann::json ExportFarField(const FarFieldInputs& in, std::vector<std::string>* outputs);

}  // namespace nfp::pipeline::internal
