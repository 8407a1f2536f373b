#include "nfp/resample/resample.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <memory>
#include <mutex>
#include <thread>

#include "nfp/core/error.h"
#include "nfp/resample/photometry.h"
#include "resample/internal.h"

namespace nfp::resample {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

constexpr int kMaxSubsamplesPerAxis = 8;
constexpr int kMaxDraws = 1000;
constexpr int kMaxThreads = 1024;
constexpr double kMaxDepthM = 1000.0;
constexpr int kMaxDepthLayers = 256;

}  // namespace

std::string MethodName(Method m) {
  switch (m) {
    case Method::kNearestCamera: return "nearest";
    case Method::kDirectionInterpolation: return "interpolate";
    case Method::kSplat: return "splat";
    case Method::kDepthInterpolation: return "depth";
  }
  NFP_CHECK(false);
  return {};
}

Method ParseMethod(const std::string& name) {
  for (Method m : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kSplat, Method::kDepthInterpolation}) {
    if (name == MethodName(m)) return m;
  }
  throw Error({.field = "method", .value = name, .rule = "must be one of nearest, interpolate, splat, depth"});
}

void ResampleOptions::Validate() const {
  ValidateGridShape(grid, "grid");
  if (subsamples_per_axis < 1 || subsamples_per_axis > kMaxSubsamplesPerAxis) {
    throw Error({.field = "subsamples_per_axis", .value = std::to_string(subsamples_per_axis),
                 .rule = "must be in [1, " + std::to_string(kMaxSubsamplesPerAxis) + "]"});
  }
  if (spatial_subsamples_per_axis < 0 || spatial_subsamples_per_axis > kMaxSubsamplesPerAxis) {
    throw Error({.field = "spatial_subsamples_per_axis", .value = std::to_string(spatial_subsamples_per_axis),
                 .rule = "must be in [0, " + std::to_string(kMaxSubsamplesPerAxis) + "] (0: as subsamples_per_axis)"});
  }
  if (grazing_subsamples_per_axis < 1 || grazing_subsamples_per_axis > kMaxSubsamplesPerAxis) {
    throw Error({.field = "grazing_subsamples_per_axis", .value = std::to_string(grazing_subsamples_per_axis),
                 .rule = "must be in [1, " + std::to_string(kMaxSubsamplesPerAxis) +
                         "] (at most subsamples_per_axis: the same count in every cell)"});
  }
  if (calibration_draws < 0 || calibration_draws > kMaxDraws) {
    throw Error({.field = "calibration_draws", .value = std::to_string(calibration_draws),
                 .rule = "must be in [0, " + std::to_string(kMaxDraws) + "]"});
  }
  if (threads < 0 || threads > kMaxThreads) {
    throw Error({.field = "threads", .value = std::to_string(threads),
                 .rule = "must be in [0, " + std::to_string(kMaxThreads) + "]"});
  }
  if (!(depth_max_m >= 0 && depth_max_m < kMaxDepthM)) {
    throw Error({.field = "depth_max_m", .value = std::to_string(depth_max_m),
                 .rule = "must be in [0, " + std::to_string(kMaxDepthM) + ") metres (0: automatic)"});
  }
  if (depth_max_layers < 2 || depth_max_layers > kMaxDepthLayers) {
    throw Error({.field = "depth_max_layers", .value = std::to_string(depth_max_layers),
                 .rule = "must be in [2, " + std::to_string(kMaxDepthLayers) + "]"});
  }
  if (!(depth_layer_parallax_px >= kMinLayerParallaxPx && depth_layer_parallax_px <= kMaxLayerParallaxPx)) {
    throw Error({.field = "depth_layer_parallax_px", .value = std::to_string(depth_layer_parallax_px),
                 .rule = "must be in [" + std::to_string(kMinLayerParallaxPx) + ", " + std::to_string(kMaxLayerParallaxPx) + "] pixels"});
  }
  if (depth_sweep_cameras != 0 && (depth_sweep_cameras < 3 || depth_sweep_cameras > kMaxDepthSweepCameras)) {
    throw Error({.field = "depth_sweep_cameras", .value = std::to_string(depth_sweep_cameras),
                 .rule = "must be 0 (automatic) or in [3, " + std::to_string(kMaxDepthSweepCameras) + "]"});
  }
  const int64_t spatial_cells = int64_t{grid.nu()} * grid.nv();
  if (uv_begin < 0 || uv_begin >= spatial_cells) {
    throw Error({.field = "uv_begin", .value = std::to_string(uv_begin),
                 .rule = "must be in [0, " + std::to_string(spatial_cells) + ") (the grid's Nu x Nv spatial cells)"});
  }
  if (uv_end != 0 && (uv_end <= uv_begin || uv_end > spatial_cells)) {
    throw Error({.field = "uv_end", .value = std::to_string(uv_end),
                 .rule = "must be 0 (to the last) or in (uv_begin, " + std::to_string(spatial_cells) + "]"});
  }
  if (!cell_mask.empty() && static_cast<int64_t>(cell_mask.size()) != grid.samples()) {
    throw Error({.field = "cell_mask", .value = std::to_string(cell_mask.size()) + " cells",
                 .rule = "must be empty (every cell) or hold one byte per grid cell (" +
                         std::to_string(grid.samples()) + ")"});
  }
  if (method == Method::kSplat && !cell_mask.empty()) {
    throw Error({.field = "method", .value = "splat",
                 .rule = "cannot resample a subset of cells (cell_mask): its pull-push fills every cell from the whole grid"});
  }
  if (method == Method::kSplat && (uv_begin != 0 || (uv_end != 0 && uv_end != spatial_cells))) {
    throw Error({.field = "method", .value = "splat",
                 .rule = "cannot resample a block of the grid: its pull-push fills every cell from the whole grid "
                         "(nearest, interpolate and depth can)"});
  }
}

void SummarizeDepthCounts(ResampleSummary& s) {
  if (s.depth_layer_m.empty()) return;
  NFP_CHECK(s.depth_layer_counts.size() == s.depth_layer_m.size() && s.depth_layer_m.size() >= 2);
  int64_t total = 0;
  for (int64_t c : s.depth_layer_counts) total += c;
  s.depth_layers = static_cast<int>(s.depth_layer_m.size());
  s.depth_max_m = s.depth_layer_m.back();
  s.depth_step_m = s.depth_layer_m[1];
  s.depth_undecided = total > 0 ? double(s.depth_undecided_pairs) / double(total) : 0.0;
  if (total == 0) return;
  s.depth_at_patch_plane = double(s.depth_layer_counts.front()) / double(total);
  s.depth_at_deepest = double(s.depth_layer_counts.back()) / double(total);
  int64_t seen = 0;
  for (size_t i = 0; i < s.depth_layer_counts.size(); ++i) {
    seen += s.depth_layer_counts[i];
    if (2 * seen >= total) {
      s.depth_median_m = s.depth_layer_m[i];
      break;
    }
  }
}

int DepthSweepCameras(int requested) { return requested > 0 ? requested : kAutomaticSweepCameras; }

namespace internal {

int ThreadCount(int requested) {
  return requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void ParallelFor(int64_t n, int threads, const std::function<void(int64_t)>& body) {
  const int t = static_cast<int>(std::clamp<int64_t>(threads, 1, std::max<int64_t>(n, 1)));
  if (t == 1) {
    for (int64_t i = 0; i < n; ++i) body(i);
    return;
  }
  std::atomic<int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    try {
      for (int64_t i; (i = next.fetch_add(1)) < n;) body(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < t; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

std::vector<CameraView> UsedCameras(const acquisition::CaptureManifest& capture, const calibration::Calibration& c) {
  if (c.positions.size() != capture.positions.size()) {
    throw Error({.field = "calibration.positions", .value = std::to_string(c.positions.size()),
                 .rule = "must have one entry per capture position (" + std::to_string(capture.positions.size()) +
                         ")"});
  }
  std::vector<CameraView> out;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    if (!c.positions[i].used) continue;
    CameraView v;
    v.position = static_cast<int>(i);
    v.camera_from_luminaire = c.positions[i].camera_from_luminaire;
    v.centre = v.camera_from_luminaire.Inverse().translation;
    out.push_back(v);
  }
  return out;
}

int GrazingSubsamples(double k0, double k1, double l0, double l1, int s, int max_s) {
  if (max_s <= s) return s;
  const double x0 = MuFromKappa(k0), x1 = MuFromKappa(k1), y0 = MuFromKappa(l0), y1 = MuFromKappa(l1);
  const double r_near = std::hypot(std::clamp(0.0, x0, x1), std::clamp(0.0, y0, y1));
  const double r_far = std::min(1.0, std::max({std::hypot(x0, y0), std::hypot(x1, y0), std::hypot(x0, y1), std::hypot(x1, y1)}));
  if (r_far <= r_near) return s;
  // theta = asin(r): the cell's radial span in angle over its span in mu.
  const double stretch = (std::asin(r_far) - std::asin(r_near)) / (r_far - r_near);
  return std::clamp(static_cast<int>(std::lround(s * stretch)), s, max_s);
}

SampleLattice::SampleLattice(const GridShape& grid, int spatial, int s_normal, int s_grazing)
    : shape(grid), per_axis(spatial) {
  const int nk = grid.nk(), nl = grid.nl();
  directions.resize(static_cast<size_t>(nk) * nl);
  disk_fraction.resize(directions.size());
  for (int l = 0; l < nl; ++l) {
    for (int k = 0; k < nk; ++k) {
      const double k0 = double(k) / nk, k1 = double(k + 1) / nk, l0 = double(l) / nl, l1 = double(l + 1) / nl;
      const size_t kl = static_cast<size_t>(l) * nk + k;
      // Exact for cells wholly inside or outside; stratified for rim cells.
      const double corner_far = std::max({std::hypot(MuFromKappa(k0), MuFromKappa(l0)),
                                          std::hypot(MuFromKappa(k1), MuFromKappa(l0)),
                                          std::hypot(MuFromKappa(k0), MuFromKappa(l1)),
                                          std::hypot(MuFromKappa(k1), MuFromKappa(l1))});
      const double kc = std::clamp(0.5, k0, k1), lc = std::clamp(0.5, l0, l1);
      const double near = std::hypot(MuFromKappa(kc), MuFromKappa(lc));
      double fraction = corner_far <= 1.0 ? 1.0 : near >= 1.0 ? 0.0 : DiskCoverage(k0, k1, l0, l1, kRimStrata);
      auto& list = directions[kl];
      const int s = GrazingSubsamples(k0, k1, l0, l1, s_normal, s_grazing);
      if (fraction > 0) {
        for (int b = 0; b < s; ++b) {
          for (int a = 0; a < s; ++a) {
            const double mx = MuFromKappa(k0 + (k1 - k0) * (a + 0.5) / s);
            const double my = MuFromKappa(l0 + (l1 - l0) * (b + 0.5) / s);
            if (mx * mx + my * my < 1.0) list.emplace_back(mx, my);
          }
        }
        if (list.empty()) {
          // A sliver: the centroid of its inside part, from the strata DiskCoverage counts.
          Eigen::Vector2d sum = Eigen::Vector2d::Zero();
          int n = 0;
          for (int j = 0; j < kRimStrata; ++j) {
            for (int i = 0; i < kRimStrata; ++i) {
              const double mx = MuFromKappa(k0 + (k1 - k0) * (i + 0.5) / kRimStrata);
              const double my = MuFromKappa(l0 + (l1 - l0) * (j + 0.5) / kRimStrata);
              if (mx * mx + my * my < 1.0) {
                sum += Eigen::Vector2d(mx, my);
                ++n;
              }
            }
          }
          if (n > 0) list.push_back(sum / n);
          else fraction = 0;
        }
      }
      disk_fraction[kl] = fraction;
    }
  }
}

Eigen::Vector3d SampleLattice::Point(const Patch& patch, int u, int v, int a, int b) const {
  const double uu = (u + (a + 0.5) / per_axis) / shape.nu();
  const double vv = (v + (b + 0.5) / per_axis) / shape.nv();
  return patch.PointAt(uu, vv);
}

}  // namespace internal

namespace {

using internal::CameraView;

// Images in, in position order: reads position `next` while the caller
// works on the current one.
class PositionStream {
 public:
  PositionStream(const acquisition::CaptureManifest& capture, const Photometry& photometry,
                 const std::vector<CameraView>& cameras)
      : capture_(capture), photometry_(photometry), cameras_(cameras) {
    if (!cameras_.empty()) pending_ = Launch(0);
  }
  ~PositionStream() {
    if (pending_.valid()) pending_.wait();
  }
  // The image of cameras[i]; i must go 0, 1, 2, ...
  RadianceImage Next(size_t i) {
    NFP_CHECK(i < cameras_.size());
    RadianceImage image = pending_.get();
    if (i + 1 < cameras_.size()) pending_ = Launch(i + 1);
    return image;
  }
  double read_seconds() const { return read_seconds_; }

 private:
  std::future<RadianceImage> Launch(size_t i) {
    return std::async(std::launch::async, [this, i] {
      const auto start = Clock::now();
      RadianceImage image = photometry_.ReadPosition(capture_.positions[cameras_[i].position]);
      read_seconds_ += Seconds(start);  // one reader at a time: no race
      return image;
    });
  }

  const acquisition::CaptureManifest& capture_;
  const Photometry& photometry_;
  const std::vector<CameraView>& cameras_;
  std::future<RadianceImage> pending_;
  double read_seconds_ = 0;
};

}  // namespace

double ReadAllPositions(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration) {
  const auto start = Clock::now();
  const std::vector<CameraView> cameras = internal::UsedCameras(capture, calibration);
  const Photometry photometry(capture, calibration.camera);
  PositionStream stream(capture, photometry, cameras);
  for (size_t i = 0; i < cameras.size(); ++i) stream.Next(i);
  return Seconds(start);
}

ResampledLightField Resample(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration,
                             const Patch& patch, const ResampleOptions& options, const ResampleProgress& progress) {
  ResampledBlock block = ResampleBlock(capture, calibration, patch, options, progress);
  const GridShape& g = block.grid;
  ResampledLightField out;
  out.summary = block.summary;
  if (block.cells() == g.samples()) {  // the whole grid: the block's order is the grid's
    out.radiance = LightField(g, block.channels, std::move(block.radiance));
    out.noise_variance = LightField(g, block.channels, std::move(block.noise_variance));
    out.calibration_variance = LightField(g, block.channels, std::move(block.calibration_variance));
    out.coverage = std::move(block.coverage);
    return out;
  }
  // A block of the grid in the whole grid's arrays, the other cells zero.
  out.radiance = LightField(g, block.channels);
  out.noise_variance = LightField(g, block.channels);
  out.calibration_variance = LightField(g, block.channels);
  out.coverage.assign(static_cast<size_t>(g.samples()), 0);
  const int64_t spatial = int64_t{g.nu()} * g.nv(), planes = int64_t{g.nk()} * g.nl();
  for (int64_t c = 0; c < block.channels; ++c) {
    for (int64_t kl = 0; kl < planes; ++kl) {
      for (int64_t uv = block.uv_begin; uv < block.uv_end; ++uv) {
        const size_t to = static_cast<size_t>(kl * spatial + uv), from = static_cast<size_t>(block.Index(uv, kl));
        const size_t plane_to = static_cast<size_t>(c * g.samples()), plane_from = static_cast<size_t>(c * block.cells());
        out.radiance.data()[plane_to + to] = block.radiance[plane_from + from];
        out.noise_variance.data()[plane_to + to] = block.noise_variance[plane_from + from];
        out.calibration_variance.data()[plane_to + to] = block.calibration_variance[plane_from + from];
        if (c == 0) out.coverage[to] = block.coverage[from];
      }
    }
  }
  return out;
}

ResampledBlock ResampleBlock(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration,
                             const Patch& patch, const ResampleOptions& options, const ResampleProgress& progress) {
  options.Validate();
  ValidatePatch(patch, "patch " + patch.name);
  const auto start = Clock::now();
  const int threads = internal::ThreadCount(options.threads);
  const int channels = static_cast<int>(capture.channels.size());

  // The calibration and, for its share of the uncertainty, draws from it.
  std::vector<calibration::Calibration> draws;
  if (options.calibration_draws > 0) {
    draws = calibration::SampleCalibrations(calibration, options.calibration_draws, options.seed);
  }
  std::vector<const calibration::Calibration*> calibrations = {&calibration};
  for (const calibration::Calibration& d : draws) calibrations.push_back(&d);

  const std::vector<CameraView> cameras = internal::UsedCameras(capture, calibration);
  if (cameras.empty()) {
    throw Error({.field = "calibration.positions", .rule = "no position is used: nothing to resample"});
  }
  for (const calibration::Calibration* c : calibrations) {
    if (c->camera.width_px <= 0 || c->camera.height_px <= 0) {
      throw Error({.field = "calibration.camera", .rule = "has no image size"});
    }
  }
  const internal::SampleLattice lattice(options.grid,
                                       options.spatial_subsamples_per_axis > 0 ? options.spatial_subsamples_per_axis
                                                                               : options.subsamples_per_axis,
                                       options.subsamples_per_axis, options.grazing_subsamples_per_axis);

  std::shared_ptr<internal::DepthStore> images;
  if (options.method == Method::kDepthInterpolation) {
    images = std::make_shared<internal::DepthStore>();
    images->images.resize(cameras.size());
  }
  std::vector<std::unique_ptr<internal::Engine>> engines;
  for (size_t i = 0; i < calibrations.size(); ++i) {
    const bool with_noise = (i == 0);
    const std::vector<CameraView> views = internal::UsedCameras(capture, *calibrations[i]);
    if (views.size() != cameras.size()) {
      throw Error({.field = "calibration draw", .rule = "uses other positions than the calibration"});
    }
    engines.push_back(internal::MakeEngine(options, *calibrations[i], views, patch, lattice, channels, with_noise,
                                           threads, images));
  }

  // Depth-aware with the patch an aperture: every lookup is where a camera
  // sees a point through the patch, so only that part of each frame is kept
  // (the frames are what grows with the positions: docs/scaling.md).
  std::vector<internal::PixelWindow> windows;
  if (images && options.depth_aperture) {
    std::vector<std::vector<CameraView>> views;
    std::vector<const acquisition::CameraIntrinsics*> lenses;
    for (const calibration::Calibration* c : calibrations) {
      views.push_back(internal::UsedCameras(capture, *c));
      lenses.push_back(&c->camera);
    }
    // The sweep window's step (it depends on the lens and the camera
    // distances only); its taps reach one step beyond the points seen,
    // allowed twice over.
    const internal::DepthSweep probe(calibration.camera, cameras, patch, 0.0, 0.0, 2, 1.0, 3, 2, true);
    windows = internal::ApertureWindows(views, lenses, patch, 2 * probe.window_step_m());
  }

  // Photometry under the calibration's lens (the draws' lenses differ from it
  // in vignetting by far less than the noise).
  const Photometry photometry(capture, calibration.camera, options.response_corrections);
  int64_t saturated = 0;
  {
    PositionStream stream(capture, photometry, cameras);
    for (size_t i = 0; i < cameras.size(); ++i) {
      RadianceImage image = stream.Next(i);
      saturated += image.saturated_px;
      for (auto& e : engines) e->AddPosition(static_cast<int>(i), image);
      if (images) {
        images->images[i] = windows.empty() ? internal::DepthImage(image)
                                            : internal::DepthImage(internal::CropToWindow(image, windows[i]));
      }
      if (progress) progress("positions", static_cast<int64_t>(i + 1), static_cast<int64_t>(cameras.size()));
    }
    ResampledBlock out = engines[0]->Finish(progress);
    out.summary.read_seconds = stream.read_seconds();
    const int64_t cells = out.cells();
    out.calibration_variance.assign(static_cast<size_t>(cells * channels), 0.0f);
    if (engines.size() > 1) {
      // Per-cell variance over the draws in which the cell is covered
      // (Welford, in double): a draw that moves the hull's edge across a
      // cell says nothing about its radiance's uncertainty.
      const size_t n = out.radiance.size();
      std::vector<double> mean(n, 0.0), m2(n, 0.0);
      std::vector<int> count(static_cast<size_t>(cells), 0);
      for (size_t d = 1; d < engines.size(); ++d) {
        const ResampledBlock r = engines[d]->Finish({});
        for (int64_t j = 0; j < cells; ++j) {
          if (!r.coverage[static_cast<size_t>(j)]) continue;
          const int k = ++count[static_cast<size_t>(j)];
          for (int c = 0; c < channels; ++c) {
            const size_t o = static_cast<size_t>(c * cells + j);
            const double x = r.radiance[o];
            const double delta = x - mean[o];
            mean[o] += delta / k;
            m2[o] += delta * (x - mean[o]);
          }
        }
        if (progress) progress("draws", static_cast<int64_t>(d), static_cast<int64_t>(engines.size() - 1));
      }
      for (int64_t j = 0; j < cells; ++j) {
        const int k = count[static_cast<size_t>(j)];
        // An uncovered cell has no calibration uncertainty to speak of.
        if (!out.coverage[static_cast<size_t>(j)] || k < 2) continue;
        for (int c = 0; c < channels; ++c) {
          const size_t o = static_cast<size_t>(c * cells + j);
          out.calibration_variance[o] = static_cast<float>(m2[o] / (k - 1));
        }
      }
    }
    out.summary.positions_used = static_cast<int>(cameras.size());
    out.summary.saturated_px = saturated;
    out.summary.calibration_draws = options.calibration_draws;
    out.summary.threads = threads;
    out.summary.cells = options.grid.samples();
    out.summary.seconds = Seconds(start);
    return out;
  }
}

}  // namespace nfp::resample
