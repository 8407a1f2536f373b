// libFuzzer harness for the Zemax binary source-file reader: arbitrary bytes
// as a ray file must parse or end in nfp::Error, never crash, abort or
// allocate beyond what the bytes hold; a parsed header must account for
// every byte, and its rays must check or end in nfp::Error.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/photometry/zemax_source.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const nfp::photometry::ZemaxSourceHeader h = nfp::photometry::ParseZemaxSourceHeader(bytes, size, "fuzz");
    if (nfp::photometry::kZemaxHeaderBytes + h.rays * h.record_bytes() != size) __builtin_trap();
    if (h.description.size() > nfp::photometry::kZemaxDescriptionBytes) __builtin_trap();
    std::vector<float> rays((size - nfp::photometry::kZemaxHeaderBytes) / 4);
    std::memcpy(rays.data(), bytes.data() + nfp::photometry::kZemaxHeaderBytes, rays.size() * 4);
    nfp::photometry::CheckZemaxSourceRays(h, rays.data(), h.rays, 0, "fuzz");
  } catch (const nfp::Error&) {
  }
  return 0;
}
