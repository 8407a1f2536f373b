// render::RenderView and what it needs: rays, patch hits, point evaluation,
// look-at cameras, exposure and tone mapping. Kept apart from the pictures'
// writers (render.cc: OpenCV, OpenImageIO, YAML) so that the same code builds
// for the browser (viewer/wasm/, WebAssembly) with Eigen alone.
#include "nfp/render/render.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>

#include "nfp/codec/internal/point_eval.h"  // EvalDense follows the codec's point-evaluation rules
#include "nfp/core/error.h"
#include "nfp/core/grid.h"

namespace nfp::render {
namespace {



constexpr int kMaxImageSide_px = 16384;
constexpr int kMaxSamplesPerAxis = 16;
// Rays closer than this to the patch plane's direction (|d . N|) miss: the
// hit point would be numerically meaningless.
constexpr double kGrazingCosine = 1e-12;


void ValidateCamera(const CameraIntrinsics& camera) {
  auto bad = [](const std::string& field, double value, const std::string& rule) {
    throw Error({.field = "camera." + field, .value = std::to_string(value), .rule = rule});
  };
  if (camera.width_px < 1 || camera.width_px > kMaxImageSide_px)
    bad("width_px", camera.width_px, "must be in [1, 16384]");
  if (camera.height_px < 1 || camera.height_px > kMaxImageSide_px)
    bad("height_px", camera.height_px, "must be in [1, 16384]");
  if (!(std::isfinite(camera.fx) && camera.fx > 0)) bad("fx", camera.fx, "must be positive and finite");
  if (!(std::isfinite(camera.fy) && camera.fy > 0)) bad("fy", camera.fy, "must be positive and finite");
  if (!std::isfinite(camera.cx)) bad("cx", camera.cx, "must be finite");
  if (!std::isfinite(camera.cy)) bad("cy", camera.cy, "must be finite");
  for (double d : camera.distortion)
    if (!std::isfinite(d)) bad("distortion", d, "must be finite");
}

void ValidatePose(const Pose& pose) {
  const bool finite = pose.rotation.allFinite() && pose.translation.allFinite();
  const double orthogonality = (pose.rotation.transpose() * pose.rotation - Eigen::Matrix3d::Identity()).norm();
  // Poses come from rvec/tvec or a look-at construction: orthonormal to rounding.
  constexpr double kRotationTolerance = 1e-6;
  if (!finite || orthogonality > kRotationTolerance || pose.rotation.determinant() < 0) {
    throw Error({.field = "camera_from_luminaire", .rule = "must be a finite rigid transform (a rotation and a translation)"});
  }
}

// Where one sub-pixel ray landed: which field, which output pixel.
struct RowHits {
  std::vector<float> points;    // rows of 4
  std::vector<int> pixel;       // x of the pixel each point belongs to
  std::vector<float> values;    // evaluated, channels per point
};

void EvalField(const PatchField& field, codec::Interpolation interpolation, RowHits& hits) {
  const size_t n = hits.pixel.size();
  const int channels = field.compressed ? field.compressed->channels() : field.dense->channels();
  hits.values.resize(n * channels);
  if (field.compressed) {
    // Chunks stay below the size at which EvalBatch starts threads of its
    // own: the rows are already spread over threads.
    constexpr size_t kChunk = 1 << 15;
    const std::span<const float> points(hits.points);
    const std::span<float> values(hits.values);
    for (size_t begin = 0; begin < n; begin += kChunk) {
      const size_t count = std::min(kChunk, n - begin);
      field.compressed->EvalBatch(points.subspan(4 * begin, 4 * count), interpolation,
                                  values.subspan(begin * channels, count * channels));
    }
    return;
  }
  for (size_t i = 0; i < n; ++i) {
    // Through float, as CompressedLightField::EvalBatch reads its points.
    const std::array<double, 4> q = {hits.points[4 * i], hits.points[4 * i + 1], hits.points[4 * i + 2],
                                     hits.points[4 * i + 3]};
    EvalDense(*field.dense, q, interpolation, &hits.values[i * channels]);
  }
}

// IntersectPatch for many rays from one eye: what depends only on the patch
// and the eye (the bitangent, the eye's distance along the normal) once, not
// once a ray (IntersectPatch was 40 % of a view's time: perf,
// bench/render_bench). The same operations in the same order: the same bits.
class PatchFromEye {
 public:
  PatchFromEye(const Patch& patch, const Eigen::Vector3d& origin)
      : patch_(patch), origin_(origin), bitangent_(patch.bitangent()),
        normal_offset_((patch.origin - origin).dot(patch.normal)) {}

  PatchHit Intersect(const Eigen::Vector3d& direction) const {
    PatchHit hit;
    const double along_normal = direction.dot(patch_.normal);
    if (!(std::abs(along_normal) > kGrazingCosine)) return hit;
    const double t = normal_offset_ / along_normal;
    if (!(t > 0.0)) return hit;
    const Eigen::Vector3d offset = origin_ + t * direction - patch_.origin;
    const double u = offset.dot(patch_.tangent) / patch_.width_m;
    const double v = offset.dot(bitangent_) / patch_.height_m;
    if (!(u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0)) return hit;
    hit.hit = true;
    hit.front = along_normal < 0.0;
    hit.distance_m = t;
    // d = -direction leaves the patch; clamp only against rounding at |mu| = 1.
    hit.q = {u, v, std::clamp(KappaFromMu(-direction.dot(patch_.tangent)), 0.0, 1.0),
             std::clamp(KappaFromMu(-direction.dot(bitangent_)), 0.0, 1.0)};
    return hit;
  }

 private:
  const Patch& patch_;
  Eigen::Vector3d origin_;
  Eigen::Vector3d bitangent_;
  double normal_offset_;
};

}  // namespace

void RenderOptions::Validate() const {
  if (samples_per_axis < 1 || samples_per_axis > kMaxSamplesPerAxis) {
    throw Error({.field = "samples_per_axis", .value = std::to_string(samples_per_axis), .rule = "must be in [1, 16]"});
  }
  for (float b : background)
    if (!std::isfinite(b)) throw Error({.field = "background", .value = std::to_string(b), .rule = "must be finite"});
  if (threads < 0) throw Error({.field = "threads", .value = std::to_string(threads), .rule = "must be >= 0"});
}

bool DecodePays(const codec::CompressedLightField& field, int64_t rays, const RenderOptions& options) {
  const uint64_t bytes = static_cast<uint64_t>(field.shape().samples()) * field.channels() * sizeof(float);
  // A quadrilinear ray reads 16 cells, a nearest one 1; a decode costs about
  // as much per sample as one cell's walk (bench/render_bench.cc measures both).
  const int64_t cells_per_ray = options.interpolation == codec::Interpolation::kQuadrilinear ? 16 : 1;
  return bytes <= options.max_decode_bytes && field.shape().samples() <= cells_per_ray * rays;
}

PatchHit IntersectPatch(const Patch& patch, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  return PatchFromEye(patch, origin).Intersect(direction);
}

void EvalDense(const LightField& field, const std::array<double, 4>& q, codec::Interpolation interpolation,
               float* out) {
  const int channels = field.channels();
  codec::EvalPoint(field.shape(), channels, q, interpolation,
                   [&](const std::array<int, 4>& i, float* values) {
                     for (int c = 0; c < channels; ++c) values[c] = field.at(i[0], i[1], i[2], i[3], c);
                   },
                   out);
}

View RenderView(std::span<const PatchField> fields, const CameraIntrinsics& camera,
                const Pose& camera_from_luminaire, const RenderOptions& options) {
  options.Validate();
  ValidateCamera(camera);
  ValidatePose(camera_from_luminaire);
  if (fields.empty()) throw Error({.field = "fields", .rule = "at least one patch is needed"});
  int channels = 0;
  for (size_t f = 0; f < fields.size(); ++f) {
    const PatchField& field = fields[f];
    const std::string name = "fields[" + std::to_string(f) + "]";
    if (field.patch == nullptr || (field.compressed == nullptr) == (field.dense == nullptr)) {
      throw Error({.field = name, .rule = "needs a patch and exactly one of a compressed or a dense light field"});
    }
    ValidatePatch(*field.patch, name + ".patch");
    const int c = field.compressed ? field.compressed->channels() : field.dense->channels();
    if (c < 1 || c > kMaxChannels) throw Error({.field = name, .value = std::to_string(c), .rule = "channels must be in [1, 4]"});
    if (field.dense && field.dense->data().size() != static_cast<size_t>(c) * field.dense->samples()) {
      throw Error({.field = name, .rule = "the dense light field is empty"});
    }
    if (channels != 0 && c != channels) {
      throw Error({.field = name, .value = std::to_string(c),
                   .rule = "every light field must have the same channel count (" + std::to_string(channels) + ")"});
    }
    channels = c;
  }

  const int width = camera.width_px, height = camera.height_px;
  const int s = options.samples_per_axis;
  // Compressed fields small enough are decoded once and read as arrays.
  const int64_t rays = int64_t{width} * height * s * s;
  std::vector<LightField> decoded;
  decoded.reserve(fields.size());  // `local` points into it
  std::vector<PatchField> local(fields.begin(), fields.end());
  for (PatchField& field : local) {
    if (field.compressed && DecodePays(*field.compressed, rays, options)) {
      decoded.push_back(field.compressed->Decode());
      field = {.patch = field.patch, .dense = &decoded.back()};
    }
  }
  fields = local;
  const double rays_per_pixel = s * s;  // dividing keeps a fully covered pixel's coverage exactly 1
  View view;
  view.radiance.width = width;
  view.radiance.height = height;
  view.radiance.channels = channels;
  view.radiance.data.assign(static_cast<size_t>(width) * height * channels, 0.0f);
  view.coverage.assign(static_cast<size_t>(width) * height, 0.0f);

  const Pose luminaire_from_camera = camera_from_luminaire.Inverse();
  const Eigen::Vector3d eye = luminaire_from_camera.translation;
  // Without distortion, Unproject's Newton solve returns its starting point,
  // the normalised pixel (a, b, 1): skip it, and rotate and normalise that
  // once, from a per column and b per row. The undistortion was a third of
  // a pinhole view's time and the two normalisations another (perf,
  // bench/render_bench).
  const bool pinhole = std::all_of(camera.distortion.begin(), camera.distortion.end(), [](double d) { return d == 0.0; });
  const Eigen::Matrix3d& rotation = luminaire_from_camera.rotation;
  std::vector<double> column_a(static_cast<size_t>(width) * s);
  for (int x = 0; x < width; ++x)
    for (int i = 0; i < s; ++i) column_a[static_cast<size_t>(x) * s + i] = (x + (i + 0.5) / s - 0.5 - camera.cx) / camera.fx;
  auto ray_at = [&](int x, int y, int i, int j) -> Eigen::Vector3d {
    if (!pinhole) {
      const Eigen::Vector2d pixel(x + (i + 0.5) / s - 0.5, y + (j + 0.5) / s - 0.5);
      return (rotation * camera.Unproject(pixel)).normalized();
    }
    const double a = column_a[static_cast<size_t>(x) * s + i];
    const double b = (y + (j + 0.5) / s - 0.5 - camera.cy) / camera.fy;
    return (a * rotation.col(0) + b * rotation.col(1) + rotation.col(2)) * (1.0 / std::sqrt(a * a + b * b + 1.0));
  };

  std::vector<PatchFromEye> from_eye;
  for (const PatchField& field : fields) from_eye.emplace_back(*field.patch, eye);

  std::atomic<int> next_row{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    std::vector<RowHits> hits(fields.size());
    std::vector<double> acc(static_cast<size_t>(width) * channels);
    std::vector<int> hit_count(width);
    for (int y = next_row++; y < height; y = next_row++) {
      try {
        for (RowHits& h : hits) {
          h.points.clear();
          h.pixel.clear();
        }
        std::fill(acc.begin(), acc.end(), 0.0);
        std::fill(hit_count.begin(), hit_count.end(), 0);
        for (int x = 0; x < width; ++x) {
          for (int j = 0; j < s; ++j) {
            for (int i = 0; i < s; ++i) {
              const Eigen::Vector3d ray = ray_at(x, y, i, j);
              int best = -1;
              PatchHit best_hit;
              for (size_t f = 0; f < fields.size(); ++f) {
                const PatchHit hit = from_eye[f].Intersect(ray);
                if (hit.front && (best < 0 || hit.distance_m < best_hit.distance_m)) {
                  best = static_cast<int>(f);
                  best_hit = hit;
                }
              }
              if (best < 0) continue;
              RowHits& h = hits[best];
              for (double q : best_hit.q) h.points.push_back(static_cast<float>(q));
              h.pixel.push_back(x);
              ++hit_count[x];
            }
          }
        }
        for (size_t f = 0; f < fields.size(); ++f) {
          RowHits& h = hits[f];
          if (h.pixel.empty()) continue;
          EvalField(fields[f], options.interpolation, h);
          for (size_t k = 0; k < h.pixel.size(); ++k)
            for (int c = 0; c < channels; ++c) acc[static_cast<size_t>(h.pixel[k]) * channels + c] += h.values[k * channels + c];
        }
        for (int x = 0; x < width; ++x) {
          const size_t p = static_cast<size_t>(y) * width + x;
          const int missed = s * s - hit_count[x];
          for (int c = 0; c < channels; ++c) {
            const double sum = acc[static_cast<size_t>(x) * channels + c] + missed * double{options.background[c]};
            view.radiance.data[p * channels + c] = static_cast<float>(sum / rays_per_pixel);
          }
          view.coverage[p] = static_cast<float>(hit_count[x] / rays_per_pixel);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next_row = height;  // the others stop at their next row
      }
    }
  };
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, height);
  if (threads <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (std::thread& thread : pool) thread.join();
  }
  if (failure) std::rethrow_exception(failure);
  return view;
}

View RenderLightFieldView(const codec::CompressedLightField& field, const CameraIntrinsics& camera,
                          const Pose& camera_from_luminaire, const RenderOptions& options) {
  return RenderLightFieldView(field, field.patch(), camera, camera_from_luminaire, options);
}

View RenderLightFieldView(const codec::CompressedLightField& field, const Patch& patch,
                          const CameraIntrinsics& camera, const Pose& camera_from_luminaire,
                          const RenderOptions& options) {
  const PatchField one{.patch = &patch, .compressed = &field};
  return RenderView(std::span<const PatchField>(&one, 1), camera, camera_from_luminaire, options);
}

View RenderLightFieldView(const LightField& field, const Patch& patch, const CameraIntrinsics& camera,
                          const Pose& camera_from_luminaire, const RenderOptions& options) {
  const PatchField one{.patch = &patch, .dense = &field};
  return RenderView(std::span<const PatchField>(&one, 1), camera, camera_from_luminaire, options);
}

LookAtCamera MakeLookAtCamera(const Eigen::Vector3d& from_m, const Eigen::Vector3d& at_m, const Eigen::Vector3d& up,
                              double fov_deg, int width_px, int height_px) {
  if (!from_m.allFinite()) throw Error({.field = "--from", .rule = "must be finite"});
  if (!at_m.allFinite()) throw Error({.field = "--at", .rule = "must be finite"});
  if (!up.allFinite()) throw Error({.field = "--up", .rule = "must be finite"});
  const Eigen::Vector3d forward = at_m - from_m;
  // Metres: a camera 1 nm from its target has no direction worth the name.
  constexpr double kMinDistance_m = 1e-9;
  if (!(forward.norm() > kMinDistance_m)) throw Error({.field = "--at", .rule = "must differ from --from"});
  if (!(fov_deg > 0.0 && fov_deg < 180.0)) {
    throw Error({.field = "--fov-deg", .value = std::to_string(fov_deg), .rule = "must be in (0, 180)"});
  }
  if (width_px < 1 || width_px > kMaxImageSide_px || height_px < 1 || height_px > kMaxImageSide_px) {
    throw Error({.field = "--size", .value = std::to_string(width_px) + "x" + std::to_string(height_px),
                 .rule = "each side must be in [1, 16384]"});
  }
  const Eigen::Vector3d z = forward.normalized();
  // OpenCV's camera: x right, y down, z forward, so x = z x up.
  const Eigen::Vector3d x_raw = z.cross(up);
  // Sine of the angle between up and the view direction below which "up" is no direction.
  constexpr double kMinUpSine = 1e-6;
  if (!(x_raw.norm() > kMinUpSine * std::max(1.0, up.norm())) || !(up.norm() > 0)) {
    throw Error({.field = "--up", .rule = "must not be zero or parallel to the view direction (--at minus --from)"});
  }
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  LookAtCamera out;
  out.camera_from_luminaire.rotation.row(0) = x.transpose();
  out.camera_from_luminaire.rotation.row(1) = y.transpose();
  out.camera_from_luminaire.rotation.row(2) = z.transpose();
  out.camera_from_luminaire.translation = -(out.camera_from_luminaire.rotation * from_m);
  CameraIntrinsics& k = out.intrinsics;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx = k.fy = 0.5 * width_px / std::tan(0.5 * fov_deg * std::numbers::pi / 180.0);
  k.cx = 0.5 * (width_px - 1);
  k.cy = 0.5 * (height_px - 1);
  return out;
}

LookAtCamera MakePatchCamera(const Patch& patch, double off_normal_deg, double azimuth_deg, double fov_deg,
                             int width_px, int height_px, double distance_m) {
  ValidatePatch(patch, "patch");
  if (!(off_normal_deg >= 0.0 && off_normal_deg < 90.0)) {
    throw Error({.field = "off_normal_deg", .value = std::to_string(off_normal_deg), .rule = "must be in [0, 90)"});
  }
  if (!std::isfinite(azimuth_deg)) throw Error({.field = "azimuth_deg", .rule = "must be finite"});
  const double radius_m = distance_m > 0.0 ? distance_m : 3.0 * std::hypot(patch.width_m, patch.height_m);
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  const double theta = off_normal_deg * kDegToRad, phi = azimuth_deg * kDegToRad;
  const Eigen::Vector3d b = patch.bitangent();
  const Eigen::Vector3d direction = std::cos(theta) * patch.normal +
                                    std::sin(theta) * (std::cos(phi) * patch.tangent + std::sin(phi) * b);
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  // B is the natural up; once the camera sits nearly over the v axis, N is.
  constexpr double kMinUpSine = 0.1;
  const Eigen::Vector3d up = direction.cross(b).norm() > kMinUpSine ? b : Eigen::Vector3d(patch.normal);
  return MakeLookAtCamera(centre + radius_m * direction, centre, up, fov_deg, width_px, height_px);
}

// ----------------------------------------------------------------- pictures

double DisplayLuminance(const float* pixel, int channels) {
  if (channels >= 3) {
    return Luminance(pixel[0], pixel[1], pixel[2]);
  }
  return pixel[0];
}

double AutoExposure(const View& view, double percentile) {
  if (!(percentile > 0.0 && percentile <= 1.0)) {
    throw Error({.field = "percentile", .value = std::to_string(percentile), .rule = "must be in (0, 1]"});
  }
  std::vector<double> y;
  const int channels = view.channels();
  for (size_t p = 0; p < view.coverage.size(); ++p)
    if (view.coverage[p] > 0.0f) y.push_back(DisplayLuminance(&view.radiance.data[p * channels], channels));
  if (y.empty()) return 1.0;
  const size_t k = static_cast<size_t>(std::ceil(percentile * static_cast<double>(y.size()))) - 1;
  std::nth_element(y.begin(), y.begin() + k, y.end());
  if (y[k] > 0.0) return 1.0 / y[k];
  const double top = *std::max_element(y.begin(), y.end());
  return top > 0.0 ? 1.0 / top : 1.0;
}

namespace {

uint8_t Srgb8(double linear) {
  const double v = std::clamp(linear, 0.0, 1.0);
  const double encoded = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  // std::lround for the non-negative x here, without its libm call (a tenth
  // of a WebAssembly frame): x - floor(x) is exact below 2^52, ties round up.
  const double x = encoded * 255.0;
  if (!(x >= 0.0)) return 0;  // NaN radiance: what lround's cast gives on x86-64
  const double whole = std::floor(x);
  return static_cast<uint8_t>(whole + (x - whole >= 0.5 ? 1.0 : 0.0));
}

}  // namespace

Rgb8Image ToneMap(const View& view, double exposure) {
  if (!(std::isfinite(exposure) && exposure > 0.0)) {
    throw Error({.field = "exposure", .value = std::to_string(exposure), .rule = "must be positive and finite"});
  }
  Rgb8Image out{view.width(), view.height(), {}};
  out.rgb.resize(static_cast<size_t>(out.width) * out.height * 3);
  const int channels = view.channels();
  for (size_t p = 0; p < static_cast<size_t>(out.width) * out.height; ++p) {
    const float* pixel = &view.radiance.data[p * channels];
    if (channels >= 3) {
      for (int c = 0; c < 3; ++c) out.rgb[3 * p + c] = Srgb8(exposure * pixel[c]);
    } else {
      // Grey: one transfer function (a pow) a pixel, not three: the same codes.
      out.rgb[3 * p] = out.rgb[3 * p + 1] = out.rgb[3 * p + 2] = Srgb8(exposure * pixel[0]);
    }
  }
  return out;
}

}  // namespace nfp::render
