#include "nfp/viewer/frame_render.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::viewer {
namespace {

const codec::CompressedLightField& AtLevel(const LoadedField& field, int level) {
  return field.levels[level < 0 ? field.max_level() : std::min(level, field.max_level())];
}

}  // namespace

render::LookAtCamera MakeCamera(const CameraRequest& camera) {
  return render::MakeLookAtCamera(camera.from_m, camera.at_m, camera.up, camera.fov_deg, camera.width_px,
                                  camera.height_px);
}

render::View RenderFrame(std::span<const std::shared_ptr<const LoadedField>> fields, const FrameRequest& request,
                         int threads) {
  if (fields.empty()) throw Error({.rule = "no file could be read: nothing to render"});
  std::vector<render::PatchField> sources;
  for (const auto& field : fields) {
    const codec::CompressedLightField& f = AtLevel(*field, request.level);
    if (const LightField* decoded = field->decoded_level(request.level)) {
      sources.push_back({.patch = &f.patch(), .dense = decoded});
    } else {
      sources.push_back({.patch = &f.patch(), .compressed = &f});
    }
  }
  const render::LookAtCamera camera = MakeCamera(request.camera);
  render::RenderOptions options;
  options.interpolation = request.interpolation;
  options.threads = threads;
  // A level without a decode did not fit the viewer's limit: walk its tree
  // rather than decode it again for every frame.
  options.max_decode_bytes = 0;
  return render::RenderView(sources, camera.intrinsics, camera.camera_from_luminaire, options);
}

int CodeBytesPerPixel(const render::View& view, FrameRequest::Codes codes) {
  return codes == FrameRequest::Codes::kSrgb && view.channels() < 3 ? 1 : 3;
}

std::string CodeBytes(const render::View& view, FrameRequest::Codes codes, double exposure,
                      const ColourTable& false_colour) {
  NFP_CHECK(codes != FrameRequest::Codes::kFloat);
  const size_t pixels = static_cast<size_t>(view.width()) * view.height();
  std::string out;
  if (codes == FrameRequest::Codes::kSrgb) {
    const render::Rgb8Image rgb = render::ToneMap(view, exposure);
    if (CodeBytesPerPixel(view, codes) == 3) return std::string(rgb.rgb.begin(), rgb.rgb.end());
    out.resize(pixels);
    for (size_t p = 0; p < pixels; ++p) out[p] = static_cast<char>(rgb.rgb[3 * p]);  // grey: R = G = B
    return out;
  }
  const int channels = view.channels();
  out.assign(3 * pixels, '\0');
  for (size_t p = 0; p < pixels; ++p) {
    if (!(view.coverage[p] > 0.0f)) continue;
    const double y = render::DisplayLuminance(&view.radiance.data[p * channels], channels) * exposure;
    const auto& c = false_colour[static_cast<size_t>(std::lround(255.0 * std::clamp(y, 0.0, 1.0)))];
    for (int k = 0; k < 3; ++k) out[3 * p + k] = static_cast<char>(c[k]);
  }
  return out;
}

}  // namespace nfp::viewer
