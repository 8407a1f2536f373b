// libFuzzer harness for the response-curve CSV nfp import --response reads
// (acquisition::ParseResponseCsv): arbitrary text must parse into a curve
// that keeps the reader's promises, or end in nfp::Error (response_csv_fuzz.h).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "response_csv_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzResponseCsv(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
