// libFuzzer harness for the calibration.yaml reader
// (calibration::ReadCalibrationYaml): each input is written to
// calibration.yaml in a temporary directory of this process
// (calibration_yaml_fuzz.h). Arbitrary text must parse or end in nfp::Error;
// anything else (a crash, a sanitizer report, another exception, running out
// of memory) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "calibration_yaml_fuzz.h"
#include "fuzz_temp_dir.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzCalibrationYaml(nfp::fuzz::FuzzTempDir("nfp_calibration_fuzz_") / "calibration.yaml",
                                 std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
