// libFuzzer harness for the TM-25 ray-file reader: arbitrary bytes as a ray
// file must parse or end in nfp::Error, never crash, abort or allocate
// beyond what the bytes hold; a parsed header must account for every byte,
// and its rays must check or end in nfp::Error.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/photometry/tm25.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const nfp::photometry::Tm25Header h = nfp::photometry::ParseTm25Header(bytes, size, "fuzz");
    if (h.ray_offset + h.rays * h.record_bytes() != size) __builtin_trap();
    if (h.spectral_tables.size() > size || h.column_names.size() != static_cast<size_t>(h.additional_items))
      __builtin_trap();
    std::vector<float> rays((size - h.ray_offset) / 4);
    std::memcpy(rays.data(), bytes.data() + h.ray_offset, rays.size() * 4);
    nfp::photometry::CheckTm25Rays(h, rays.data(), h.rays, 0, "fuzz");
  } catch (const nfp::Error&) {
  }
  return 0;
}
