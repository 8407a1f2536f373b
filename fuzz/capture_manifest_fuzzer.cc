// libFuzzer harness for the capture manifest reader
// (acquisition::ReadCaptureManifest): each input is capture.yaml in a
// temporary capture directory of this process (capture_manifest_fuzz.h).
// Arbitrary text must parse or end in nfp::Error; anything else (a crash, a
// sanitizer report, another exception, running out of memory) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "capture_manifest_fuzz.h"
#include "fuzz_temp_dir.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  nfp::fuzz::MakeFuzzCaptureDir(nfp::fuzz::FuzzTempDir("nfp_capture_fuzz_"));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzCaptureManifest(nfp::fuzz::FuzzTempDir("nfp_capture_fuzz_"),
                                 std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
