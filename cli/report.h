// Human and JSON summaries of a compressed light field, shared by the commands.
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>

#include "nfp/codec/codec.h"

namespace nfp::cli {

void PrintSummary(const codec::CompressedLightField& field, std::FILE* out);
nlohmann::json SummaryJson(const codec::CompressedLightField& field);

}  // namespace nfp::cli

namespace nfp {
using codec::CompressedLightField;
using codec::EncodeOptions;
using codec::Budget;
using codec::Quantization;
}  // namespace nfp
