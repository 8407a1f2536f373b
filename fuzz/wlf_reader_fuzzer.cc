// libFuzzer harness for the .wlf reader.
//
// Each input is parsed twice: as it is (the checksums reject almost any
// mutation, which tests the section framing) and with its checksums repaired
// (which lets mutations reach every validator behind them). Bad input must
// end in nfp::Error; anything else (a crash, a sanitizer report, an
// NFP_CHECK abort, running out of memory) is a bug. A field that parses must
// also evaluate, and serialize to a file that parses again.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "wlf_testing.h"

namespace {

// Decoding allocates the dense grid; keep that to fields a fuzzer input can
// sensibly describe.
constexpr int64_t kMaxDecodeValues = int64_t{1} << 16;

void ParseAndUse(std::string_view bytes) {
  nfp::codec::CompressedLightField field;
  try {
    field = nfp::codec::ParseWlf(bytes, "fuzz");
  } catch (const nfp::Error&) {
    return;
  }
  std::vector<float> out(static_cast<size_t>(field.channels()));
  field.Eval({0.25, 0.5, 0.5, 0.75}, nfp::codec::Interpolation::kQuadrilinear, out.data());
  field.Eval({1.0, 0.0, 0.3, 0.9}, nfp::codec::Interpolation::kNearest, out.data());
  if (field.shape().samples() * field.channels() <= kMaxDecodeValues) (void)field.Decode();
  const std::string again = nfp::codec::SerializeWlf(field, 1);
  (void)nfp::codec::ParseWlf(again, "fuzz (rewritten)");  // must not throw
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  ParseAndUse(bytes);
  ParseAndUse(nfp::codec::internal::RepairWlfChecksums(bytes));
  return 0;
}
