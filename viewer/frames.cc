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

void AppendFloats(std::string& out, std::span<const float> values) {
  static_assert(std::numeric_limits<float>::is_iec559);
  const size_t at = out.size();
  out.resize(at + values.size() * sizeof(float));
  // x86-64 and arm64 are little-endian, as the wire format is.
  std::memcpy(out.data() + at, values.data(), values.size() * sizeof(float));
}

}  // namespace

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

const ColourTable& InfernoTable() {
  static const ColourTable table = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat bgr;
    cv::applyColorMap(ramp, bgr, cv::COLORMAP_INFERNO);
    ColourTable out{};
    for (int i = 0; i < 256; ++i) {
      const cv::Vec3b c = bgr.at<cv::Vec3b>(0, i);
      out[i] = {c[2], c[1], c[0]};
    }
    return out;
  }();
  return table;
}

std::string CodeBytes(const render::View& view, FrameRequest::Codes codes, double exposure) {
  return CodeBytes(view, codes, exposure, InfernoTable());
}

std::string ImageBytes(const codec::Image& image) {
  std::string out;
  AppendFloats(out, image.data);
  return out;
}

}  // namespace nfp::viewer
