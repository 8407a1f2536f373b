#include "nfp/acquisition/render.h"

#include <algorithm>
#include <thread>

#include "nfp/core/error.h"

namespace nfp::acquisition {

PixelRays::PixelRays(const CameraIntrinsics& camera, int subsamples_per_axis, uint64_t seed)
    : width_(camera.width_px), height_(camera.height_px) {
  if (subsamples_per_axis < 1 || subsamples_per_axis > 16) {
    throw Error({.field = "subsamples_per_axis", .value = std::to_string(subsamples_per_axis),
                 .rule = "must be in [1, 16]"});
  }
  const int n = subsamples_per_axis;
  samples_ = n * n;
  rays_.resize(static_cast<size_t>(width_) * height_ * samples_);
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      Rng rng(seed, 0x5a17, static_cast<uint64_t>(y) * width_ + x);
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          // OpenCV's convention: pixel (x, y) covers [x - 1/2, x + 1/2] x [y - 1/2, y + 1/2].
          const Eigen::Vector2d p(x - 0.5 + (i + rng.Uniform()) / n, y - 0.5 + (j + rng.Uniform()) / n);
          rays_[(static_cast<size_t>(y) * width_ + x) * samples_ + j * n + i] = camera.Unproject(p).cast<float>();
        }
    }
}

RgbImage RenderImage(const PixelRays& rays, const Pose& camera_from_luminaire,
                     const RadianceFunction& radiance, uint64_t seed, int threads,
                     std::atomic<int64_t>* rows_done) {
  RgbImage image{rays.width(), rays.height(),
                 std::vector<float>(static_cast<size_t>(rays.width()) * rays.height() * 3, 0.0f)};
  const Pose luminaire_from_camera = camera_from_luminaire.Inverse();
  const Eigen::Vector3d origin = luminaire_from_camera.translation;
  const size_t plane = static_cast<size_t>(rays.width()) * rays.height();
  std::atomic<int> next_row{0};
  auto work = [&] {
    for (int y = next_row++; y < rays.height(); y = next_row++) {
      for (int x = 0; x < rays.width(); ++x) {
        const uint64_t pixel = static_cast<uint64_t>(y) * rays.width() + x;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int s = 0; s < rays.samples_per_pixel(); ++s) {
          Rng rng(seed, pixel, static_cast<uint64_t>(s));
          const Ray ray{origin, luminaire_from_camera.rotation * rays.ray(x, y, s).cast<double>()};
          sum += radiance(ray, rng);
        }
        sum /= rays.samples_per_pixel();
        for (int c = 0; c < 3; ++c) image.data[c * plane + pixel] = static_cast<float>(sum[c]);
      }
      if (rows_done) ++*rows_done;
    }
  };
  const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return image;
}

}  // namespace nfp::acquisition
