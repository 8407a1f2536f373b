#include "nfp/viewer/frames.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "nfp/core/error.h"

namespace nfp::viewer {
namespace {

const codec::CompressedLightField& AtLevel(const LoadedField& field, int level) {
  return field.levels[level < 0 ? field.max_level() : std::min(level, field.max_level())];
}

void AppendFloats(std::string& out, std::span<const float> values) {
  static_assert(std::numeric_limits<float>::is_iec559);
  const size_t at = out.size();
  out.resize(at + values.size() * sizeof(float));
  // x86-64 and arm64 are little-endian, as the wire format is.
  std::memcpy(out.data() + at, values.data(), values.size() * sizeof(float));
}

}  // namespace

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

std::optional<Pick> PickPatch(std::span<const std::shared_ptr<const LoadedField>> fields, const PickRequest& request) {
  const render::LookAtCamera camera = MakeCamera(request.camera);
  // The ray through the pixel in the camera frame, then in the luminaire frame.
  const Eigen::Vector3d ray_in_camera =
      camera.intrinsics.Unproject(Eigen::Vector2d(request.x_px, request.y_px)).normalized();
  const render::Pose luminaire_from_camera = camera.camera_from_luminaire.Inverse();
  const Eigen::Vector3d origin = luminaire_from_camera.translation;
  const Eigen::Vector3d direction = luminaire_from_camera.rotation * ray_in_camera;
  std::optional<Pick> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < fields.size(); ++i) {
    const render::PatchHit hit = render::IntersectPatch(fields[i]->field.patch(), origin, direction);
    if (hit.front && hit.distance_m < best_distance) {
      best_distance = hit.distance_m;
      best = Pick{.field = i, .q = hit.q};
    }
  }
  return best;
}

codec::Image AngularSlice(const LoadedField& field, const SliceRequest& request) {
  codec::SliceOptions options;
  options.level = request.level < 0 ? -1 : std::min(request.level, field.max_level());
  return codec::PositionalSlice(field.field, request.a, request.b, options);
}

codec::Image SpatialSlice(const LoadedField& field, const SliceRequest& request) {
  codec::SliceOptions options;
  options.level = request.level < 0 ? -1 : std::min(request.level, field.max_level());
  return codec::DirectionalSlice(field.field, request.a, request.b, options);
}

namespace {
std::vector<const codec::CompressedLightField*> Patches(std::span<const std::shared_ptr<const LoadedField>> fields) {
  if (fields.empty()) throw Error({.rule = "no file could be read: nothing to compute"});
  std::vector<const codec::CompressedLightField*> patches;
  for (const auto& f : fields) patches.push_back(&f->field);
  return patches;
}
}  // namespace

photometry::IntensityTable FarField(std::span<const std::shared_ptr<const LoadedField>> fields,
                                    std::span<const std::string> names) {
  return photometry::FarFieldTable(Patches(fields), names, photometry::AngleGrid{}, photometry::PhotometricFrame{});
}

std::shared_ptr<const photometry::NearFieldIlluminance> NearField(
    std::span<const std::shared_ptr<const LoadedField>> fields, std::span<const std::string> names, int threads) {
  photometry::IlluminanceOptions options;
  options.threads = threads;
  return std::make_shared<const photometry::NearFieldIlluminance>(Patches(fields), names, options);
}

std::vector<double> Illuminance(const photometry::NearFieldIlluminance& near_field,
                                const photometry::ReceiverPlane& plane) {
  return near_field.At(plane.Points(), plane.normal());
}

std::string ViewBytes(const render::View& view) {
  std::string out;
  out.reserve(view.radiance.data.size() * sizeof(float) + view.coverage.size());
  AppendFloats(out, view.radiance.data);
  for (float c : view.coverage) out.push_back(static_cast<char>(std::lround(255.0f * std::clamp(c, 0.0f, 1.0f))));
  return out;
}

const std::array<std::array<uint8_t, 3>, 256>& InfernoTable() {
  static const std::array<std::array<uint8_t, 3>, 256> table = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat bgr;
    cv::applyColorMap(ramp, bgr, cv::COLORMAP_INFERNO);
    std::array<std::array<uint8_t, 3>, 256> out{};
    for (int i = 0; i < 256; ++i) {
      const cv::Vec3b c = bgr.at<cv::Vec3b>(0, i);
      out[i] = {c[2], c[1], c[0]};
    }
    return out;
  }();
  return table;
}

int CodeBytesPerPixel(const render::View& view, FrameRequest::Codes codes) {
  return codes == FrameRequest::Codes::kSrgb && view.channels() < 3 ? 1 : 3;
}

std::string CodeBytes(const render::View& view, FrameRequest::Codes codes, double exposure) {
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
  const auto& table = InfernoTable();
  const int channels = view.channels();
  out.assign(3 * pixels, '\0');
  for (size_t p = 0; p < pixels; ++p) {
    if (!(view.coverage[p] > 0.0f)) continue;
    const double y = render::DisplayLuminance(&view.radiance.data[p * channels], channels) * exposure;
    const auto& c = table[static_cast<size_t>(std::lround(255.0 * std::clamp(y, 0.0, 1.0)))];
    for (int k = 0; k < 3; ++k) out[3 * p + k] = static_cast<char>(c[k]);
  }
  return out;
}

std::string ImageBytes(const codec::Image& image) {
  std::string out;
  AppendFloats(out, image.data);
  return out;
}

}  // namespace nfp::viewer
