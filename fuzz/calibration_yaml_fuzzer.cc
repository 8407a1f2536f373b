// libFuzzer harness for the calibration.yaml reader
// (calibration::ReadCalibrationYaml): each input is written to
// calibration.yaml in a temporary directory of this process
// (calibration_yaml_fuzz.h). Arbitrary text must parse or end in nfp::Error;
// anything else (a crash, a sanitizer report, another exception, running out
// of memory) is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

#include "calibration_yaml_fuzz.h"

namespace {

std::filesystem::path& Dir() {
  static std::filesystem::path dir;
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::string pattern = (std::filesystem::temp_directory_path() / "nfp_calibration_fuzz_XXXXXX").string();
  if (!mkdtemp(pattern.data())) __builtin_trap();
  Dir() = pattern;
  std::atexit([] {
    std::error_code ignored;
    std::filesystem::remove_all(Dir(), ignored);
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzCalibrationYaml(Dir() / "calibration.yaml",
                                 std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
