// Human and JSON summaries of a compressed light field, shared by the commands.
#pragma once

#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "nfp/codec/codec.h"

namespace nfp::cli {

// file_bytes: the .wlf's size on disk (0: not written, not shown).
void PrintSummary(const codec::CompressedLightField& field, uint64_t file_bytes, std::FILE* out);
nlohmann::json SummaryJson(const codec::CompressedLightField& field, uint64_t file_bytes);

}  // namespace nfp::cli

namespace nfp {
using codec::CompressedLightField;
using codec::EncodeOptions;
using codec::Budget;
using codec::Quantization;
}  // namespace nfp
