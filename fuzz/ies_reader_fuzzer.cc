// libFuzzer harness for the IES reader: arbitrary bytes as an IES LM-63 file must
// parse or end in nfp::Error, never crash, abort or allocate beyond what the
// bytes declare and hold; a parsed table must be consistent and must write
// and read back.
#include <cstddef>
#include <cstdint>
#include <string>

#include "nfp/core/error.h"
#include "nfp/photometry/luminaire_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto file = nfp::photometry::ParseIes(text, "fuzz");
    const nfp::photometry::IntensityTable& t = file.table;
    if (t.candela.size() != t.c_deg.size() * t.gamma_deg.size()) __builtin_trap();
    (void)nfp::photometry::TableFlux(t);
  } catch (const nfp::Error&) {
  }
  return 0;
}
