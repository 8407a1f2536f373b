// The page's renderer (WebAssembly, in a Web Worker: viewer/web/render_worker.js):
// the files' uncompressed bytes in, frames out as the 8-bit codes the server
// would send, through the server's own functions (PrepareField, RenderFrame,
// render::AutoExposure, CodeBytes), so both draw the same pixels.
// A C interface: one result at a time, read by the worker from the module's memory.
#include <emscripten/emscripten.h>

#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "nfp/codec/wlf.h"
#include "nfp/viewer/catalog.h"
#include "nfp/viewer/frame_render.h"

namespace {

using nfp::viewer::LoadedField;

struct Module {
  std::vector<std::shared_ptr<const LoadedField>> fields;
  nfp::viewer::ColourTable false_colour{};
  std::string error;
  std::string codes;
  std::vector<unsigned char> rgba;  // the codes as the canvas's pixels (grey: R = G = B), opaque
  int width = 0, height = 0, channels = 0;
  double exposure = 0.0;
  double eval_ms = 0.0, codes_ms = 0.0;  // the last frame's RenderFrame, and its exposure and codes
};
Module& M() {
  static Module m;
  return m;
}

// The browser's memory is the limit: every level is decoded, as `nfp view`
// does within --max-decode-mb; larger levels walk the tree.
constexpr uint64_t kMaxDecodeBytes = uint64_t{1} << 30;

}  // namespace

extern "C" {

EMSCRIPTEN_KEEPALIVE void nfp_wasm_clear() { M().fields.clear(); }

// A .wlf's bytes (sections uncompressed: /api/wlf); `name` names it in errors.
// 0, or -1 with nfp_wasm_error() set.
EMSCRIPTEN_KEEPALIVE int nfp_wasm_add_file(const char* bytes, int size, const char* name) {
  try {
    auto field = std::make_shared<const LoadedField>(nfp::viewer::PrepareField(
        nfp::codec::ParseWlf(std::string_view(bytes, static_cast<size_t>(size)), name), kMaxDecodeBytes));
    M().fields.push_back(std::move(field));
    return 0;
  } catch (const std::exception& e) {
    M().error = e.what();
    return -1;
  }
}

EMSCRIPTEN_KEEPALIVE int nfp_wasm_max_level() {
  int level = 0;
  for (const auto& f : M().fields) level = std::max(level, f->max_level());
  return level;
}

// 768 bytes: the server's /api/colormap (OpenCV's inferno).
EMSCRIPTEN_KEEPALIVE void nfp_wasm_set_colour_map(const unsigned char* rgb) {
  for (int i = 0; i < 256; ++i)
    for (int k = 0; k < 3; ++k) M().false_colour[i][k] = rgb[3 * i + k];
}

// A frame as /api/frame computes it: level -1 for the full tree; codes 0 for
// sRGB (render::ToneMap), 1 for false colour; exposure <= 0 for
// render::AutoExposure of this frame. 0, or -1 with nfp_wasm_error() set.
EMSCRIPTEN_KEEPALIVE int nfp_wasm_render(int level, double fx, double fy, double fz, double ax, double ay, double az,
                                         double ux, double uy, double uz, double fov_deg, int width, int height,
                                         int codes, double exposure) {
  try {
    nfp::viewer::FrameRequest request;
    request.camera = {.from_m = {fx, fy, fz}, .at_m = {ax, ay, az}, .up = {ux, uy, uz}, .fov_deg = fov_deg,
                      .width_px = width, .height_px = height};
    request.level = level;
    request.codes = codes == 1 ? nfp::viewer::FrameRequest::Codes::kFalseColour : nfp::viewer::FrameRequest::Codes::kSrgb;
    const double start = emscripten_get_now();
    const nfp::render::View view = nfp::viewer::RenderFrame(M().fields, request, 1);
    const double rendered = emscripten_get_now();
    Module& m = M();
    m.exposure = exposure > 0.0 ? exposure : nfp::render::AutoExposure(view);
    m.codes = nfp::viewer::CodeBytes(view, request.codes, m.exposure, m.false_colour);
    // Expanded here, not in the worker's JavaScript: that loop took 3 to 7 ms
    // a 512^2 frame on a loaded machine, this one a fraction of it (viewer_bench).
    const size_t pixels = static_cast<size_t>(view.width()) * view.height();
    const bool grey = m.codes.size() == pixels;
    m.rgba.resize(4 * pixels);
    for (size_t p = 0; p < pixels; ++p) {
      for (int k = 0; k < 3; ++k) m.rgba[4 * p + k] = static_cast<unsigned char>(m.codes[grey ? p : 3 * p + k]);
      m.rgba[4 * p + 3] = 255;
    }
    m.eval_ms = rendered - start;
    m.codes_ms = emscripten_get_now() - rendered;
    m.width = view.width();
    m.height = view.height();
    m.channels = view.channels();
    return 0;
  } catch (const std::exception& e) {
    M().error = e.what();
    return -1;
  }
}

EMSCRIPTEN_KEEPALIVE const char* nfp_wasm_error() { return M().error.c_str(); }
EMSCRIPTEN_KEEPALIVE const char* nfp_wasm_result_bytes() { return M().codes.data(); }
EMSCRIPTEN_KEEPALIVE int nfp_wasm_result_size() { return static_cast<int>(M().codes.size()); }
EMSCRIPTEN_KEEPALIVE int nfp_wasm_result_width() { return M().width; }
EMSCRIPTEN_KEEPALIVE int nfp_wasm_result_height() { return M().height; }
EMSCRIPTEN_KEEPALIVE int nfp_wasm_result_channels() { return M().channels; }
EMSCRIPTEN_KEEPALIVE double nfp_wasm_result_exposure() { return M().exposure; }
EMSCRIPTEN_KEEPALIVE const unsigned char* nfp_wasm_result_rgba() { return M().rgba.data(); }
// Where the last frame's time went (ms): render::RenderView, then the exposure, the codes and their RGBA.
EMSCRIPTEN_KEEPALIVE double nfp_wasm_result_eval_ms() { return M().eval_ms; }
EMSCRIPTEN_KEEPALIVE double nfp_wasm_result_codes_ms() { return M().codes_ms; }

}  // extern "C"
