// Running the pipeline from the command line with progress bars and log
// lines on stderr: shared by nfp process and nfp demo.
#pragma once

#include <filesystem>
#include <optional>

#include "nfp/pipeline/config.h"
#include "nfp/pipeline/pipeline.h"

namespace nfp::cli {

namespace fs = std::filesystem;

// pipeline::Process with the real stages, a progress bar per long stage and
// the log on stderr; with `quiet`, neither (nothing on stderr). Throws what
// Process throws.
pipeline::ProcessResult RunPipelineWithProgress(const fs::path& capture, const pipeline::PipelineConfig& config,
                                                const fs::path& output,
                                                const std::optional<pipeline::BudgetChoice>& budget, bool quiet);

}  // namespace nfp::cli
