// libFuzzer harness for the CSV gantry log nfp import reads
// (acquisition::ParseGantryLogCsv): arbitrary text must parse into rows that
// keep the reader's promises, or end in nfp::Error (gantry_log_fuzz.h).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gantry_log_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzGantryLog(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
