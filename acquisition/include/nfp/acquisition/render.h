// Rendering what the simulated camera sees.
//
// A pixel integrates radiance over its area (a box filter) through the lens:
// n x n stratified sub-pixel positions (jittered, seeded per pixel) are
// unprojected through the distortion model to rays, which is exact to well
// under a tenth of a pixel at edges and corners for n >= 4. The rays depend
// only on the intrinsics, so they are computed once per camera and reused at
// every gantry position.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/tracer.h"

namespace nfp::acquisition {

// The sub-pixel rays of a camera, in the camera frame.
class PixelRays {
 public:
  // Throws nfp::Error if the lens model cannot be inverted at a sub-pixel
  // position (a model that folds over inside the image).
  PixelRays(const CameraIntrinsics& camera, int subsamples_per_axis, uint64_t seed);

  int width() const { return width_; }
  int height() const { return height_; }
  int samples_per_pixel() const { return samples_; }
  // Unit direction of sub-sample s of pixel (x, y), camera frame.
  const Eigen::Vector3f& ray(int x, int y, int s) const {
    return rays_[(static_cast<size_t>(y) * width_ + x) * samples_ + s];
  }

 private:
  int width_ = 0, height_ = 0, samples_ = 1;
  std::vector<Eigen::Vector3f> rays_;
};

// An RGB float image, planar: data[c * width * height + y * width + x].
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<float> data;
  float* channel(int c) { return data.data() + static_cast<size_t>(c) * width * height; }
  const float* channel(int c) const { return data.data() + static_cast<size_t>(c) * width * height; }
};

// Radiance (RGB, cd/m^2 for Y) arriving along a world-frame ray.
using RadianceFunction = std::function<Eigen::Vector3d(const Ray& ray_in_world, Rng& rng)>;

// Renders the camera at `camera_from_luminaire` (world = luminaire frame):
// each pixel the mean radiance of its sub-sample rays. Rows are spread over
// `threads` threads (0: all cores); `rng` streams are seeded from (seed,
// pixel index), so the image does not depend on the thread count.
// `rows_done`, when given, is advanced as rows finish (for progress bars).
RgbImage RenderImage(const PixelRays& rays, const Pose& camera_from_luminaire,
                     const RadianceFunction& radiance, uint64_t seed, int threads = 0,
                     std::atomic<int64_t>* rows_done = nullptr);

}  // namespace nfp::acquisition
