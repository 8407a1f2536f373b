// libFuzzer harness for the .npy reader: arbitrary bytes must parse or end in
// nfp::Error, never crash, abort or allocate beyond the bytes they bring.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "nfp/core/error.h"
#include "nfp/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nfp::io::NpyArray array =
        nfp::io::ParseNpy(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    // The shape must account for the data it came with.
    size_t elements = 1;
    for (int64_t d : array.shape) elements *= static_cast<size_t>(d);
    if (elements != array.data.size()) __builtin_trap();
  } catch (const nfp::Error&) {
  }
  return 0;
}
