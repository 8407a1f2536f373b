// libFuzzer harness for resample.shard.yaml (resample::ParseResampleShardManifest):
// arbitrary text must parse into a consistent manifest or end in nfp::Error
// (resample_shard_fuzz.h).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "resample_shard_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nfp::fuzz::FuzzResampleShardManifest(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
