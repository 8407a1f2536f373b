// libFuzzer harness for the pipeline configuration reader
// (pipeline::ParsePipelineConfig, what `nfp process -c` reads; the checks are
// in pipeline_config_fuzz.h). Arbitrary text must parse or end in nfp::Error;
// anything else (a crash, a sanitizer report, another exception, running out
// of memory) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "pipeline_config_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzPipelineConfig(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
