// libFuzzer harness for nfp view's request parser: arbitrary text read as an
// HTTP query ("key=value&..."), as the server hands it over, must parse or
// end in nfp::Error for each kind of request, never crash or abort.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "nfp/core/error.h"
#include "nfp/viewer/request.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  nfp::viewer::Params params;
  for (size_t begin = 0; begin <= text.size();) {
    const size_t end = std::min(text.find('&', begin), text.size());
    const std::string_view item = text.substr(begin, end - begin);
    const size_t eq = item.find('=');
    params.emplace(std::string(item.substr(0, eq)), eq == std::string_view::npos ? "" : std::string(item.substr(eq + 1)));
    begin = end + 1;
  }
  try {
    const nfp::viewer::FrameRequest frame = nfp::viewer::ParseFrameRequest(params);
    // An accepted camera must be one render can build.
    nfp::viewer::MakeCamera(frame.camera);
  } catch (const nfp::Error&) {
  }
  try {
    nfp::viewer::ParsePickRequest(params);
  } catch (const nfp::Error&) {
  }
  try {
    nfp::viewer::ParseSliceRequest(params, "u", "v");
  } catch (const nfp::Error&) {
  }
  try {
    if (nfp::viewer::ParseFileRequest(params) < 0) __builtin_trap();
  } catch (const nfp::Error&) {
  }
  try {
    // An accepted plane must be one photometry can use.
    nfp::viewer::ParseIlluminanceRequest(params).plane.Validate();
  } catch (const nfp::Error&) {
  }
  return 0;
}
