// The encode stage's codec options (docs/pipeline.md, "Configuration":
// `encode:` and `--budget`), shared by the encode stage, the held-out check
// and the report's rate-distortion curves. Internal to the pipeline library.
#pragma once

#include <cstdint>

#include <nlohmann/json.hpp>

#include "nfp/codec/codec.h"
#include "nfp/core/patch.h"
#include "nfp/pipeline/config.h"

namespace nfp::pipeline::internal {

// The codec's options for a budget choice; kAuto sizes the compression against
// the predicted measurement error, `measurement_rms` (noise and calibration)
// and `sampling_rms` (the held-out positions') in quadrature, units of L.
// Fills `chosen` with what report.json's encode.budget records.
codec::EncodeOptions EncodeOptionsFor(const PipelineConfig& config, const BudgetChoice& budget, const Patch& patch,
                                      double measurement_rms, double sampling_rms, nlohmann::json* chosen);

// report.json's encode.stats; file_bytes: the .wlf's size as written.
nlohmann::json StatsJson(const codec::EncodeStats& s, uint64_t file_bytes);

}  // namespace nfp::pipeline::internal
