// The plane sweep behind depth-aware interpolation (internal.h DepthSweep).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "nfp/core/error.h"
#include "nfp/resample/grid_support.h"
#include "resample/internal.h"

namespace nfp::resample::internal {
namespace {

// The window of parallel rays the cameras' agreement is measured over: the
// ray itself and four neighbours kDepthWindowPixels pixels' footprint away
// on the patch, along its tangent and bitangent. One ray alone cannot tell a
// uniform tube from a uniform gap; a window that straddles an edge can.
constexpr int kDepthWindowTaps = 5;
// Measured on the default lamp (true calibration, 16x16x32x32): 12.9 %
// relative RMS at 4 pixels, 13.1 % at 2, 13.2 % at 1.
constexpr double kDepthWindowPixels = 4.0;
// A layer must beat the shallower best by this fraction to be chosen: within
// it the cameras agree as well, and the nearer surface is the one in front.
// (0 and 0.1 measured within 0.1 % relative RMS of it on the lamp.)
constexpr double kDeeperLayerMargin = 0.02;
// Floor of the agreement's denominator, relative to the brightest tap: keeps
// a window of dark pixels (noise only) from looking inconsistent by division.
constexpr double kRelativeFloor = 1e-3;
// Where no layer along a ray is photo-consistent (the best one's variance
// over its squared mean above kConsistentCost: the cameras' spread above
// about 30 % of their mean), a second floor, kRayLightFloor of the brightest
// layer compared along the ray: a dark layer's disagreement is then weighed
// against the light the ray could take, not against its own darkness.
// Relative to the layer alone, one camera of six catching a sphere's edge in
// one tap of an otherwise dark window costs more (5) than half of them seeing
// the sphere (1), so rays beside a glowing sphere took its light. Where some
// layer is consistent (a tube, a lamp in the room) the cost stays relative:
// the floor everywhere let a dim housing's or wall's small disagreements beat
// a bright source's (true calibration, 16x16x32x32, one run each: the floor
// everywhere at 0.1 took the room at 160 positions from 12.17 % to 12.87 %,
// its flux from 0.999 to 0.989; gated, at 0.25, 12.15 % and 0.998, while the
// spheres at 80 went from 8.64 % and flux 1.018 to 7.60 % and 1.007).
constexpr double kConsistentCost = 0.1;
constexpr double kRayLightFloor = 0.25;
// The cameras' disagreement counts only beyond this many times what image
// noise alone would give it (a chi-square of 10 degrees of freedom for three
// cameras and five taps: 3 times its mean is 4.5 standard deviations above).
constexpr double kNoiseAllowance = 3.0;
// Every this many layers first, then the ones around the best.
constexpr int kCoarseStride = 3;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Whether px lies inside the image's bilinear lookup range.
bool InImage(const DepthImage& image, const Eigen::Vector2d& px) {
  return px.x() >= 0.0 && px.y() >= 0.0 && px.x() <= image.FrameWidth() - 1.0 && px.y() <= image.FrameHeight() - 1.0;
}

// The mean over channels of a bilinear lookup and its noise variance; false
// outside the image or where a pixel has no usable value (NaN, which the
// sum carries through). The sweep's inner loop: a tight form of Bilinear,
// with the variance of the top-left pixel standing for its neighbours'.
bool ChannelMean(const DepthImage& image, const Eigen::Vector2d& px, float* mean, float* variance) {
  if (!InImage(image, px)) return false;
  const int x0 = std::min(static_cast<int>(px.x()), image.FrameWidth() - 2), y0 = std::min(static_cast<int>(px.y()), image.FrameHeight() - 2);
  NFP_CHECK(image.WindowHolds(x0, y0));
  const float fx = static_cast<float>(px.x() - x0), fy = static_cast<float>(px.y() - y0);
  float sum = 0, var = 0;
  for (int c = 0; c < image.channels; ++c) {
    const size_t o = image.FrameOffset(c, x0, y0), below = o + static_cast<size_t>(image.width);
    const float r00 = image.Radiance(o), r10 = image.Radiance(o + 1), r01 = image.Radiance(below),
                r11 = image.Radiance(below + 1);
    const float top = r00 + fx * (r10 - r00);
    const float bottom = r01 + fx * (r11 - r01);
    sum += top + fy * (bottom - top);
    var += image.Variance(o);
  }
  if (std::isnan(sum)) return false;
  const float n = static_cast<float>(image.channels);
  const float weights2 = ((1 - fx) * (1 - fx) + fx * fx) * ((1 - fy) * (1 - fy) + fy * fy);
  *mean = sum / n;
  *variance = var * weights2 / (n * n);
  return true;
}

}  // namespace

double CameraSpacing(const std::vector<CameraView>& cameras, const Patch& patch) {
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  std::vector<Eigen::Vector3d> dirs;
  for (const CameraView& c : cameras) dirs.push_back((c.centre - centre).normalized());
  return MedianNearestAngle(dirs);
}

double MedianCameraDistance(const std::vector<CameraView>& cameras, const Patch& patch) {
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  std::vector<double> distance;
  for (const CameraView& c : cameras) distance.push_back((c.centre - centre).norm());
  return Median(distance);
}

DepthSweep::DepthSweep(const acquisition::CameraIntrinsics& camera, const std::vector<CameraView>& cameras,
                       const Patch& patch, double camera_spacing_rad, double max_depth_m, int max_layers,
                       double layer_parallax_px, int sweep_cameras, int min_seen, bool aperture)
    : visibility_(camera, patch), patch_(&patch), sweep_cameras_(sweep_cameras), min_seen_(min_seen), aperture_(aperture) {
  NFP_CHECK(max_layers >= 2);
  NFP_CHECK(sweep_cameras >= 3 && sweep_cameras <= kMaxSweepCameras);
  NFP_CHECK(min_seen >= 2 && min_seen <= sweep_cameras);
  const double D = std::max(MedianCameraDistance(cameras, patch), 1e-6);
  // Nearest-neighbour angle, as seen from the patch centre; with a single
  // camera there is no parallax to resolve and the layers are spaced evenly.
  const double dtheta = camera_spacing_rad;
  const double zmax = max_depth_m > 0 ? max_depth_m : 0.5 * std::max(patch.width_m, patch.height_m);
  const double wmax = zmax / (zmax + D);
  // The parallax between neighbouring cameras is fx * dtheta * w pixels.
  NFP_CHECK(layer_parallax_px > 0);
  const double dw = dtheta > 0 ? layer_parallax_px / (camera.fx * dtheta) : wmax;
  const int n = std::clamp(static_cast<int>(std::ceil(wmax / dw)) + 1, 2, max_layers);
  for (int i = 0; i < n; ++i) {
    const double w = wmax * i / (n - 1);
    depth_.push_back(w * D / (1.0 - w));
  }
  window_step_m_ = kDepthWindowPixels * D / camera.fx;
}

bool DepthSweep::Sample(const CameraView& view, const DepthImage& image, const Eigen::Vector3d& x, float* value,
                        float* variance) const {
  Eigen::Vector2d px;
  return Pixel(view, x, &px) && InImage(image, px) && Bilinear(image, px, value, variance);
}
Eigen::Vector3d DepthSweep::PointAt(const Eigen::Vector3d& p, const Eigen::Vector3d& d, int layer) const {
  return PointAtDepth(p, d, depth_[static_cast<size_t>(layer)]);
}

Eigen::Vector3d DepthSweep::PointAtDepth(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double depth_m) const {
  return p - (depth_m / std::max(d.dot(patch_->normal), 1e-6)) * d;
}

bool DepthSweep::ThroughPatch(const CameraView& view, const Eigen::Vector3d& x) const {
  if (!aperture_) return true;
  const Eigen::Vector3d to_camera = view.centre - x;
  const double along = to_camera.dot(patch_->normal);
  if (!(along > 0.0)) return false;
  const Eigen::Vector3d r = x + (-(x - patch_->origin).dot(patch_->normal) / along) * to_camera - patch_->origin;
  const double u = r.dot(patch_->tangent), v = r.dot(patch_->bitangent());
  return u >= 0.0 && u <= patch_->width_m && v >= 0.0 && v <= patch_->height_m;
}

bool DepthSweep::Pixel(const CameraView& view, const Eigen::Vector3d& x, Eigen::Vector2d* px) const {
  return ThroughPatch(view, x) && visibility_.Project(view, x, px);
}

DepthSweep::Agreement DepthSweep::LayerCost(const Eigen::Vector3d& p, const Eigen::Vector3d& d, int layer, const Window& window,
                             const std::vector<CameraView>& views, const std::vector<DepthImage>& images) const {
  const Eigen::Vector3d x = PointAt(p, d, layer);
  // The window's taps in each camera: its centre projected, the neighbours
  // by the projection's derivative along the patch (window.step), which
  // barely changes over the sweep's depths.
  float s[kDepthWindowTaps][kMaxSweepCameras], var[kDepthWindowTaps][kMaxSweepCameras];
  int valid[kDepthWindowTaps] = {};
  for (int i = 0; i < window.cameras.count; ++i) {
    const size_t cam = static_cast<size_t>(window.cameras.ids[static_cast<size_t>(i)]);
    Eigen::Vector2d centre;
    if (!window.ok[i] || !Pixel(views[cam], x, &centre)) continue;
    const Eigen::Vector2d taps[kDepthWindowTaps] = {centre, centre + window.step_t[i], centre - window.step_t[i],
                                                    centre + window.step_b[i], centre - window.step_b[i]};
    for (int t = 0; t < kDepthWindowTaps; ++t) {
      float y, y_var;
      if (ChannelMean(images[cam], taps[t], &y, &y_var)) {
        var[t][valid[t]] = y_var;
        s[t][valid[t]++] = y;
      }
    }
  }
  double num = 0, noise = 0, den = 0, peak = 0;
  for (int t = 0; t < kDepthWindowTaps; ++t) {
    // Part of the window unseen by all but one camera: no verdict at this layer.
    const int n = valid[t];
    if (n < std::min(min_seen_, window.cameras.count)) return Agreement{std::numeric_limits<double>::infinity(), 0.0};
    double mean = 0, mean_var = 0;
    for (int i = 0; i < n; ++i) {
      mean += s[t][i];
      mean_var += var[t][i];
    }
    mean /= n;
    mean_var /= n;
    for (int i = 0; i < n; ++i) num += (s[t][i] - mean) * (s[t][i] - mean) / n;
    noise += mean_var * (n - 1) / n;  // what image noise alone puts into num, on average
    den += mean * mean;
    peak = std::max(peak, std::abs(mean));
  }
  const double floor = kRelativeFloor * peak;
  // Disagreement within the noise is agreement: layers the noise cannot tell
  // apart tie at zero, and the tie goes to the shallower one.
  return Agreement{std::max(0.0, num - kNoiseAllowance * noise), den + kDepthWindowTaps * floor * floor};
}

int DepthSweep::Pick(const std::vector<Agreement>& agreement) {
  double brightest = 0, best_relative = std::numeric_limits<double>::infinity();
  for (const Agreement& a : agreement) {
    if (!std::isfinite(a.excess)) continue;
    brightest = std::max(brightest, a.energy);
    best_relative = std::min(best_relative, a.energy > 0 ? a.excess / a.energy : 0.0);
  }
  const double floor = best_relative > kConsistentCost ? kRayLightFloor * brightest : 0.0;
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  for (size_t layer = 0; layer < agreement.size(); ++layer) {
    const Agreement& a = agreement[layer];
    if (std::isnan(a.excess)) continue;
    const double denominator = a.energy + floor;
    double c = a.excess;  // infinite: unseen
    if (std::isfinite(c)) c = denominator > 0 ? c / denominator : 0.0;  // all dark: they agree
    if (c < best_cost * (1.0 - kDeeperLayerMargin) || (std::isinf(best_cost) && c < best_cost)) {
      best_cost = c;
      best = static_cast<int>(layer);
    }
  }
  return best;
}

DepthSweep::Window DepthSweep::MakeWindow(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                          const SweepCameras& ids, const std::vector<CameraView>& views) const {
  const Eigen::Vector3d t = patch_->tangent * window_step_m_, b = patch_->bitangent() * window_step_m_;
  Window window;
  window.cameras = ids;
  const Eigen::Vector3d x0 = PointAt(p, d, 0);
  for (int i = 0; i < ids.count; ++i) {
    const CameraView& view = views[static_cast<size_t>(ids.ids[static_cast<size_t>(i)])];
    Eigen::Vector2d c, ct, cb;
    // The pixel steps from the patch plane, where every camera of the
    // triangle sees the ray's own point.
    window.ok[i] = Pixel(view, x0, &c) && Pixel(view, x0 + t, &ct) && Pixel(view, x0 + b, &cb);
    window.step_t[i] = ct - c;
    window.step_b[i] = cb - c;
  }
  return window;
}

int DepthSweep::ChooseAmong(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const SweepCameras& ids,
                            const std::vector<int>& candidates, const std::vector<CameraView>& views,
                            const std::vector<DepthImage>& images) const {
  const Window window = MakeWindow(p, d, ids, views);
  std::vector<Agreement> cost(static_cast<size_t>(layers()));
  for (int layer : candidates) cost[static_cast<size_t>(layer)] = LayerCost(p, d, layer, window, views, images);
  return Pick(cost);
}

int DepthSweep::ChooseLayer(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const SweepCameras& ids,
                            const std::vector<CameraView>& views, const std::vector<DepthImage>& images) const {
  // The cameras count equally here: the weights say how much each camera's
  // value counts, but the depth must be one all three agree on, or the
  // nearest camera alone would decide it and say nothing.
  const Window window = MakeWindow(p, d, ids, views);
  // Coarse to fine: every kCoarseStride-th layer, then the layers around the
  // best of those; the cost is smooth in depth over a stride (a pixel or two
  // of parallax per layer) everywhere but at the window's own edges.
  std::vector<Agreement> cost(static_cast<size_t>(layers()));
  auto evaluate = [&](int layer) {
    if (!std::isnan(cost[static_cast<size_t>(layer)].excess)) return;
    cost[static_cast<size_t>(layer)] = LayerCost(p, d, layer, window, views, images);
  };
  for (int layer = 0; layer < layers(); layer += kCoarseStride) evaluate(layer);
  evaluate(layers() - 1);
  const int coarse = Pick(cost);
  for (int layer = std::max(0, coarse - kCoarseStride + 1); layer <= std::min(layers() - 1, coarse + kCoarseStride - 1); ++layer) {
    evaluate(layer);
  }
  return Pick(cost);
}

}  // namespace nfp::resample::internal
