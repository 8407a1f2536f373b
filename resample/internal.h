// Internals of resampling shared by its methods (see nfp/resample/resample.h).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/resample/photometry.h"
#include "nfp/resample/resample.h"

namespace nfp::resample::internal {

// Strata per axis of DiskCoverage for rim cells.
inline constexpr int kRimStrata = 64;

int ThreadCount(int requested);
// Runs body(i) for i in [0, n) on `threads` threads; each i once. Rethrows
// the first exception.
void ParallelFor(int64_t n, int threads, const std::function<void(int64_t)>& body);

// A used position under one calibration.
struct CameraView {
  int position = 0;  // index into the manifest's positions
  acquisition::Pose camera_from_luminaire;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // camera centre, luminaire frame
};
// Throws nfp::Error if the calibration's positions do not match the capture's.
std::vector<CameraView> UsedCameras(const acquisition::CaptureManifest& capture, const calibration::Calibration& c);

// Direction sub-samples per axis for the cell [k0, k1) x [l0, l1) in kappa:
// s times the cell's radial span in angle over its span in mu, in [s, max_s]
// (ResampleOptions::grazing_subsamples_per_axis).
int GrazingSubsamples(double k0, double k1, double l0, double l1, int s, int max_s);

// The sub-sample lattice: per (u, v) cell per_axis^2 spatial points at the
// strata midpoints; per (k, l) cell the direction sub-samples (mu_x, mu_y),
// the strata midpoints inside the disk of GrazingSubsamples(..., angular,
// grazing) strata per axis, and the inside fraction.
struct SampleLattice {
  SampleLattice(const GridShape& grid, int spatial, int angular, int grazing);
  Eigen::Vector3d Point(const Patch& patch, int u, int v, int a, int b) const;

  GridShape shape;
  int per_axis = 1;
  std::vector<std::vector<Eigen::Vector2d>> directions;  // index l * Nk + k
  std::vector<double> disk_fraction;
};

// A Delaunay triangulation of camera directions (mu_x, mu_y) as seen from
// one patch point, with point location.
class DirectionTriangulation {
 public:
  // Directions are triangulated and interpolated in azimuthal equidistant
  // coordinates (theta / 90 deg along the azimuth), not in mu: in mu the rings
  // of a gantry crowd towards the rim (mu = sin theta), and a radiance that
  // falls off with theta is concave in mu there, so linear weights in mu
  // underestimate it between rings. Corners come back in these coordinates.
  // angular = false keeps mu itself (ResampleOptions::angular_triangulation).
  explicit DirectionTriangulation(bool angular = true) : angular_(angular) {}
  Eigen::Vector2d Coordinates(const Eigen::Vector2d& mu) const;
  // `mu` are the directions, `ids` what each stands for (camera indices).
  void Build(const std::vector<Eigen::Vector2d>& mu, const std::vector<int>& ids);
  // For q inside a triangle: its three ids and barycentric weights, true.
  // Outside the hull (or fewer than 3 non-collinear points): false.
  bool Locate(const Eigen::Vector2d& q, std::array<int, 3>& ids, std::array<double, 3>& weights,
              std::array<Eigen::Vector2d, 3>* corners = nullptr) const;
  int triangles() const { return static_cast<int>(tris_.size()); }

 private:
  struct Tri {
    std::array<int, 3> v;      // indices into mu_
    Eigen::Vector2d origin;    // mu_[v[0]]
    Eigen::Matrix2d inverse;   // (b - a, c - a)^-1
  };
  bool angular_;
  std::vector<Eigen::Vector2d> mu_;  // in Coordinates()
  std::vector<int> ids_;
  std::vector<Tri> tris_;
  static constexpr int kBuckets = 16;  // per axis over mu in [-1, 1]
  std::vector<int> bucket_start_, bucket_tris_;
};

// Where a camera sees patch point p: the pixel (bilinear lookup range) and the
// light direction's cosines (mu_x, mu_y); false if it does not see it.
struct Visibility {
  const acquisition::CameraIntrinsics* camera;
  const Patch* patch;
  double max_field2 = 0;  // squared undistorted field radius at the image corners, with margin

  Visibility(const acquisition::CameraIntrinsics& c, const Patch& p) : camera(&c), patch(&p) {
    // A distorted projection can fold points from far outside the lens's
    // field back into the image: reject anything beyond the corners' field.
    constexpr double kFieldMargin = 1.1;
    const double w = c.width_px - 1.0, h = c.height_px - 1.0;
    for (const Eigen::Vector2d& px : {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0), Eigen::Vector2d(0, h),
                                       Eigen::Vector2d(w, h)}) {
      const Eigen::Vector3d r = c.Unproject(px);
      max_field2 = std::max(max_field2, (r.head<2>() / r.z()).squaredNorm());
    }
    max_field2 *= kFieldMargin * kFieldMargin;
  }

  // Where the camera images luminaire point x (before the image bounds);
  // false behind it or beyond the lens's field.
  bool Project(const CameraView& view, const Eigen::Vector3d& x, Eigen::Vector2d* pixel) const {
    const Eigen::Vector3d q = view.camera_from_luminaire * x;
    if (!(q.z() > 0.0)) return false;
    if ((q.head<2>() / q.z()).squaredNorm() > max_field2) return false;
    *pixel = camera->Project(q);
    return true;
  }

  bool Sees(const CameraView& view, const Eigen::Vector3d& p, Eigen::Vector2d* pixel, Eigen::Vector2d* mu) const {
    const Eigen::Vector3d d = view.centre - p;
    if (!(d.dot(patch->normal) > 0.0)) return false;
    Eigen::Vector2d px;
    if (!Project(view, p, &px)) return false;
    if (!(px.x() >= 0.0 && px.y() >= 0.0 && px.x() <= camera->width_px - 1.0 && px.y() <= camera->height_px - 1.0)) {
      return false;
    }
    if (pixel) *pixel = px;
    if (mu) {
      const Eigen::Vector3d n = d.normalized();
      *mu = Eigen::Vector2d(n.dot(patch->tangent), n.dot(patch->bitangent()));
    }
    return true;
  }
};

// Bilinear lookup of every channel at `px` (inside the lookup range); false
// if any of the four pixels has no usable value. `variance` may be null.
bool Bilinear(const RadianceImage& image, const Eigen::Vector2d& px, float* value, float* variance);

// The arithmetic of both Bilinear overloads, for any frame with
// FrameWidth/FrameHeight, WindowHolds, FrameOffset and channels, whose
// values at an offset `radiance_at(o)` and `variance_at(o)` give.
template <class Image, class RadianceAt, class VarianceAt>
bool BilinearLookup(const Image& image, const Eigen::Vector2d& px, const RadianceAt& radiance_at,
                    const VarianceAt& variance_at, float* value, float* variance) {
  const int w = image.FrameWidth(), h = image.FrameHeight();
  const int x0 = std::clamp(static_cast<int>(std::floor(px.x())), 0, std::max(w - 2, 0));
  const int y0 = std::clamp(static_cast<int>(std::floor(px.y())), 0, std::max(h - 2, 0));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  NFP_CHECK(w < 2 || h < 2 || image.WindowHolds(x0, y0));
  const double fx = std::clamp(px.x() - x0, 0.0, 1.0), fy = std::clamp(px.y() - y0, 0.0, 1.0);
  const double wts[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  const int xs[4] = {x0, x1, x0, x1}, ys[4] = {y0, y0, y1, y1};
  for (int c = 0; c < image.channels; ++c) {
    double v = 0, var = 0;
    for (int i = 0; i < 4; ++i) {
      const size_t o = image.FrameOffset(c, xs[i], ys[i]);
      const float r = radiance_at(o);
      if (std::isnan(r)) return false;
      v += wts[i] * r;
      if (variance) var += wts[i] * wts[i] * variance_at(o);
    }
    value[c] = static_cast<float>(v);
    if (variance) variance[c] = static_cast<float>(var);
  }
  return true;
}

// IEEE 754 binary16 (half) of a float, rounded to nearest even; infinities
// and NaN kept, magnitudes past 65504 infinite.
uint16_t FloatToHalf(float value);
// The float a binary16 stands for (exact: every half is a float).
inline float HalfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t{h & 0x8000u} << 16, exponent = (h >> 10) & 0x1fu, mantissa = h & 0x3ffu;
  if (exponent == 0) {  // zero or subnormal: mantissa x 2^-24, exact in float
    const float m = static_cast<float>(mantissa) * 5.9604644775390625e-8f;
    return sign ? -m : m;
  }
  const uint32_t bits = sign | (exponent == 31 ? 0x7f800000u | (mantissa << 13) : ((exponent + 112u) << 23) | (mantissa << 13));
  float out;
  std::memcpy(&out, &bits, sizeof out);
  return out;
}

// A frame (or its window) as the depth sweep keeps it for the whole
// resampling: every used position's, so what its memory grows with
// (docs/scaling.md). Radiance and variance are binary16 times a
// power-of-two scale per image (its largest finite value under 2^15):
// 11 significant bits, a relative rounding of at most 2^-11, far below the
// frames' noise; NaN (no usable pixel) and infinite variance are kept.
// The layout and frame coordinates are the RadianceImage's.
class DepthImage {
 public:
  DepthImage() = default;
  explicit DepthImage(const RadianceImage& image);

  int width = 0, height = 0, channels = 0;
  int x0 = 0, y0 = 0, frame_width = 0, frame_height = 0;  // as RadianceImage's

  int FrameWidth() const { return frame_width > 0 ? frame_width : width; }
  int FrameHeight() const { return frame_height > 0 ? frame_height : height; }
  size_t FrameOffset(int c, int x, int y) const { return (static_cast<size_t>(c) * height + (y - y0)) * width + (x - x0); }
  bool WindowHolds(int x, int y) const { return x >= x0 && y >= y0 && x + 1 - x0 < width && y + 1 - y0 < height; }
  float Radiance(size_t offset) const { return HalfToFloat(radiance_[offset]) * radiance_scale_; }
  float Variance(size_t offset) const { return HalfToFloat(variance_[offset]) * variance_scale_; }
  size_t bytes() const { return (radiance_.size() + variance_.size()) * sizeof(uint16_t); }

 private:
  float radiance_scale_ = 1, variance_scale_ = 1;
  std::vector<uint16_t> radiance_, variance_;
};
// Bilinear's lookup in a DepthImage (the same arithmetic, on the decoded values).
bool Bilinear(const DepthImage& image, const Eigen::Vector2d& px, float* value, float* variance);

// Depth-aware lookup (Method::kDepthInterpolation): a plane sweep over
// layers parallel to the patch, behind it. For a wanted ray (P, d) and a
// layer at depth z the ray meets X = P - z / (d . N) d; each camera of the
// direction triangle is looked up where it sees X (its own ray towards X),
// not where it sees P: the Lumigraph's depth correction (Gortler et al. 1996)
// with depth from photo-consistency (plane-sweep stereo). The layer chosen is
// the one whose cameras agree best over a small window of parallel rays
// around (P, d) (kDepthWindowTaps), relative to the radiance there (and,
// where no layer is consistent, to the brightest layer along the ray); ties
// go to the shallower layer (a nearer surface occludes a farther one).
// The cameras whose agreement decides a ray's depth: its direction
// triangle's three first, then the next nearest in direction. More than the
// three whose values are blended: cameras at several baselines do not all
// alias at the same wrong depth on a periodic structure (louver blades),
// as multiple-baseline stereo has it (Okutomi and Kanade, 1993).
inline constexpr int kMaxSweepCameras = kMaxDepthSweepCameras;
struct SweepCameras {
  std::array<int, kMaxSweepCameras> ids{};
  int count = 0;
};

// The median angle between neighbouring cameras as seen from the patch
// centre (MedianNearestAngle): what spaces a sweep's layers and chooses its
// cameras (DepthSweepCameras). 0 with fewer than two cameras.
double CameraSpacing(const std::vector<CameraView>& cameras, const Patch& patch);
// The median distance from the patch centre to the cameras (0 with none).
double MedianCameraDistance(const std::vector<CameraView>& cameras, const Patch& patch);

class DepthSweep {
 public:
  // Layers from 0 to `max_depth_m` (0: half the patch's longer side),
  // uniform in z / (z + D) with D the median camera distance from the patch
  // centre, spaced for `layer_parallax_px` pixels of parallax between
  // neighbouring cameras on rays along the patch normal, at most
  // `max_layers`.
  // `sweep_cameras` decide a depth (see SweepCameras); a layer counts only
  // where at least `min_seen` of them see each tap of the window through the
  // patch.
  // `aperture`: the patch is the only way light leaves (a housing's
  // opening), so a camera whose view of a point behind it crosses the plane
  // outside it does not see that point (ThroughPatch).
  // `camera_spacing_rad`: CameraSpacing(cameras, patch), computed once by
  // the caller for every sweep it makes.
  DepthSweep(const acquisition::CameraIntrinsics& camera, const std::vector<CameraView>& cameras, const Patch& patch,
             double camera_spacing_rad, double max_depth_m, int max_layers, double layer_parallax_px, int sweep_cameras,
             int min_seen, bool aperture);

  int layers() const { return static_cast<int>(depth_.size()); }
  int cameras() const { return sweep_cameras_; }
  double depth(int layer) const { return depth_[static_cast<size_t>(layer)]; }
  double window_step_m() const { return window_step_m_; }

  // Channel values (and variances, if not null) of `image` where camera
  // `view` sees luminaire point x through the patch; false outside the
  // patch or its image, or unusable.
  bool Sample(const CameraView& view, const DepthImage& image, const Eigen::Vector3d& x, float* value,
              float* variance) const;

  // The layer whose cameras (ids into `views` / `images`) agree best for the
  // ray leaving p in direction d (unit, luminaire frame); -1 if the window
  // is seen at no layer.
  int ChooseLayer(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const SweepCameras& ids,
                  const std::vector<CameraView>& views, const std::vector<DepthImage>& images) const;
  bool aperture() const { return aperture_; }
  // The same among `candidates` alone (layers a neighbouring ray chose).
  int ChooseAmong(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const SweepCameras& ids,
                  const std::vector<int>& candidates, const std::vector<CameraView>& views,
                  const std::vector<DepthImage>& images) const;

  // The point at layer `layer` (or depth_m behind the patch plane) on the
  // ray leaving p in direction d.
  Eigen::Vector3d PointAt(const Eigen::Vector3d& p, const Eigen::Vector3d& d, int layer) const;
  Eigen::Vector3d PointAtDepth(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double depth_m) const;

 private:
  // The cameras of a ray and their pixel steps for the window's taps.
  struct Window {
    SweepCameras cameras;
    std::array<bool, kMaxSweepCameras> ok{};
    std::array<Eigen::Vector2d, kMaxSweepCameras> step_t, step_b;
  };
  // Whether the ray from x to the camera leaves through the patch: the light
  // field is known only there, and a camera whose view of a point behind the
  // patch crosses the plane outside it sees something else (the housing of
  // a luminaire, or light the patch does not carry).
  bool ThroughPatch(const CameraView& view, const Eigen::Vector3d& x) const;
  Window MakeWindow(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const SweepCameras& ids,
                    const std::vector<CameraView>& views) const;
  // Where camera `view` sees luminaire point x through the patch (before the image bounds).
  bool Pixel(const CameraView& view, const Eigen::Vector3d& x, Eigen::Vector2d* px) const;
  // The cameras' disagreement at one layer beyond what image noise gives it
  // (infinite where part of the window is unseen, NaN: not evaluated), and
  // the window's light there (its taps' squared means), which Pick weighs it
  // against.
  struct Agreement {
    double excess = std::numeric_limits<double>::quiet_NaN();
    double energy = 0;
  };
  Agreement LayerCost(const Eigen::Vector3d& p, const Eigen::Vector3d& d, int layer, const Window& window,
                   const std::vector<CameraView>& views, const std::vector<DepthImage>& images) const;
  // The shallowest layer no deeper one beats by the margin, each layer's
  // disagreement relative to its light, plus a share of the brightest
  // compared layer's where none is consistent (kRayLightFloor); -1 if none
  // was seen.
  static int Pick(const std::vector<Agreement>& agreement);

  Visibility visibility_;
  const Patch* patch_;
  int sweep_cameras_ = 3;
  int min_seen_ = 2;
  bool aperture_ = true;
  std::vector<double> depth_;
  double window_step_m_ = 0;
};

// One resampling under one calibration, fed the positions in order.
class Engine {
 public:
  virtual ~Engine() = default;
  // `camera` indexes the CameraView list the engine was made with.
  virtual void AddPosition(int camera, const RadianceImage& image) = 0;
  // Radiance, noise variance (if made with_noise), coverage and the summary's
  // cell counts, of the block the options name. calibration_variance is left empty.
  virtual ResampledBlock Finish(const ResampleProgress& progress) = 0;
};

// What depth-aware interpolation keeps across a resampling: every used
// position's image, in camera order (its lookups go anywhere in an image,
// not only where a camera sees the lattice's points), and the depth chosen
// per (spatial sub-sample point, direction cell) by the first engine to
// finish. The calibration draws' engines reuse that depth instead of
// sweeping again: the depth is the scene's, and a draw moves each camera's
// lookups by a fraction of a pixel, far less than a layer's parallax.
struct DepthStore {
  std::vector<DepthImage> images;
  std::vector<float> depth_m;  // point * (Nk * Nl) + kl; empty until chosen
  double max_depth_m = 0;      // the sweep's range, once chosen
};

// A window of a frame: columns [x0, x1), rows [y0, y1).
struct PixelWindow {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
// Per camera (views[k][i]: camera i under calibration k, lens lenses[k]),
// the window of its frame that holds every pixel a depth sweep with the
// patch an aperture can look up under any of the calibrations: the image of
// the patch dilated by reach_m in its plane (the sweep window's taps reach
// beyond the points seen through it), with a margin; the whole frame where
// part of that outline is behind the camera or beyond its field.
std::vector<PixelWindow> ApertureWindows(const std::vector<std::vector<CameraView>>& views,
                                         const std::vector<const acquisition::CameraIntrinsics*>& lenses,
                                         const Patch& patch, double reach_m);
// `image` (a whole frame) cut to `window`: the same values at the same frame
// coordinates (RadianceImage::FrameOffset), the rest of the frame dropped.
RadianceImage CropToWindow(const RadianceImage& image, const PixelWindow& window);

// `images` is needed (and filled by the caller before Finish) for
// Method::kDepthInterpolation only.
std::unique_ptr<Engine> MakeEngine(const ResampleOptions& options, const calibration::Calibration& calibration,
                                   const std::vector<CameraView>& cameras, const Patch& patch,
                                   const SampleLattice& lattice, int channels, bool with_noise, int threads,
                                   std::shared_ptr<DepthStore> images = nullptr);

// The hull coverage of the sub-samples of every (k, l) cell at every (u, v)
// cell, from geometry alone (cameras that see each spatial sub-sample point):
// the fraction, in grid order (channel-less).
std::vector<float> HullCoverage(bool angular_triangulation, const calibration::Calibration& calibration, const std::vector<CameraView>& cameras,
                                const Patch& patch, const SampleLattice& lattice, int threads);

}  // namespace nfp::resample::internal
