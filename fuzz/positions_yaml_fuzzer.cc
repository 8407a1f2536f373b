// libFuzzer harness for positions.yaml (acquisition::ParsePositionsYaml and
// its writer): arbitrary text must parse, and then write and read back as
// the same list, or end in nfp::Error (positions_yaml_fuzz.h).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "fuzz_temp_dir.h"
#include "positions_yaml_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string scratch = (nfp::fuzz::FuzzTempDir("nfp_positions_fuzz_") / "positions.yaml").string();
  nfp::fuzz::FuzzPositionsYaml(std::string_view(reinterpret_cast<const char*>(data), size), scratch);
  return 0;
}
