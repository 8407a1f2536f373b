// The three resamplers behind internal::Engine (the direction triangulation
// they share is in triangulation.cc).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "nfp/core/error.h"
#include "resample/internal.h"

namespace nfp::resample::internal {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

int64_t SpatialPoints(const SampleLattice& lattice) {
  return int64_t{lattice.shape.nu()} * lattice.shape.nv() * lattice.per_axis * lattice.per_axis;
}

// The block's outputs, zero (uncovered).
ResampledBlock EmptyBlock(const GridShape& g, int channels, int64_t uv_begin, int64_t uv_end) {
  ResampledBlock out;
  out.grid = g;
  out.channels = channels;
  out.uv_begin = uv_begin;
  out.uv_end = uv_end;
  const size_t cells = static_cast<size_t>(out.cells());
  out.radiance.assign(cells * channels, 0.0f);
  out.noise_variance.assign(cells * channels, 0.0f);
  out.coverage.assign(cells, 0);
  return out;
}

// Fills the summary's cell counts from the block's coverage and the lattice.
void CountCells(const SampleLattice& lattice, ResampledBlock& out) {
  int64_t covered = 0, uncovered = 0, outside = 0;
  for (size_t kl = 0; kl < lattice.disk_fraction.size(); ++kl) {
    const bool inside = lattice.disk_fraction[kl] > 0;
    for (int64_t uv = out.uv_begin; uv < out.uv_end; ++uv) {
      if (!inside) ++outside;
      else if (out.coverage[static_cast<size_t>(out.Index(uv, static_cast<int64_t>(kl)))]) ++covered;
      else ++uncovered;
    }
  }
  out.summary.covered_cells = covered;
  out.summary.uncovered_cells = uncovered;
  out.summary.outside_disk_cells = outside;
}

// ---- Nearest camera and direction interpolation ----

class InterpolationEngine : public Engine {
 public:
  InterpolationEngine(const ResampleOptions& options, const calibration::Calibration& calibration,
                      const std::vector<CameraView>& cameras, const Patch& patch, const SampleLattice& lattice,
                      int channels, bool with_noise, int threads, std::shared_ptr<DepthStore> images)
      : nearest_(options.method == Method::kNearestCamera),
        depth_(std::move(images)),
        angular_(options.angular_triangulation),
        camera_(calibration.camera),
        cameras_(cameras),
        patch_(patch),
        lattice_(lattice),
        visibility_(camera_, patch_),
        channels_(channels),
        with_noise_(with_noise),
        threads_(threads),
        points_(SpatialPoints(lattice)) {
    const GridShape& g = lattice.shape;
    uv_begin_ = options.uv_begin;
    uv_end_ = options.uv_end > 0 ? options.uv_end : int64_t{g.nu()} * g.nv();
    cell_mask_ = options.cell_mask;
    KeepPoints(options.method == Method::kDepthInterpolation && options.depth_max_m <= 0);
    const size_t n = kept_.size() * channels_ * cameras_.size();
    value_.assign(n, kNaN);
    if (with_noise_) variance_.assign(n, kNaN);
    mu_.assign(kept_.size() * cameras_.size(), Eigen::Vector2f(kNaN, kNaN));
    if (options.method == Method::kDepthInterpolation) {
      NFP_CHECK(depth_ != nullptr);
      depth_wanted_ = true;
      depth_max_m_ = options.depth_max_m;
      depth_max_layers_ = options.depth_max_layers;
      depth_layer_parallax_px_ = options.depth_layer_parallax_px;
      depth_aperture_ = options.depth_aperture;
      fill_depths_ = options.depth_fill;
      depth_sweep_cameras_ = options.depth_sweep_cameras;
    }
  }

  void AddPosition(int camera, const RadianceImage& image) override {
    const CameraView& view = cameras_[static_cast<size_t>(camera)];
    const int s = lattice_.per_axis;
    const GridShape& g = lattice_.shape;
    // One task per s^2 kept points (one spatial cell's, in a block).
    const int64_t chunk = int64_t{s} * s;
    const int64_t kept = static_cast<int64_t>(kept_.size());
    ParallelFor((kept + chunk - 1) / chunk, threads_, [&](int64_t task) {
      for (int64_t i = task * chunk; i < std::min(kept, (task + 1) * chunk); ++i) {
        const int64_t p = kept_[static_cast<size_t>(i)];
        const int a = static_cast<int>(p % s), b = static_cast<int>(p / s % s);
        const int64_t uv = p / chunk;
        const int u = static_cast<int>(uv % g.nu()), v = static_cast<int>(uv / g.nu());
        Eigen::Vector2d px, mu;
        if (!visibility_.Sees(view, lattice_.Point(patch_, u, v, a, b), &px, &mu)) continue;
        const size_t o = Offset(camera, p) * channels_;
        if (!Bilinear(image, px, &value_[o], with_noise_ ? &variance_[o] : nullptr)) {
          for (int c = 0; c < channels_; ++c) value_[o + c] = kNaN;
          continue;
        }
        mu_[Offset(camera, p)] = mu.cast<float>();
      }
    });
  }

  ResampledBlock Finish(const ResampleProgress& progress) override {
    const GridShape& g = lattice_.shape;
    const int s = lattice_.per_axis;
    const int nkl = g.nk() * g.nl();
    ResampledBlock out = EmptyBlock(g, channels_, uv_begin_, uv_end_);
    const int64_t cells = out.cells();
    std::atomic<int64_t> done{0};
    std::mutex progress_mutex;
    const int64_t units = uv_end_ - uv_begin_;
    // The first engine to finish sweeps and keeps its depths; the others reuse them.
    const bool reuse_depth = depth_wanted_ && !depth_->depth_m.empty();
    double pilot_depth_m = 0;
    if (depth_wanted_) {
      cell_direction_ = CellDirections();
      camera_spacing_rad_ = CameraSpacing(cameras_, patch_);
      double range = reuse_depth ? depth_->max_depth_m : depth_max_m_;
      if (range <= 0) range = pilot_depth_m = PilotDepthRange();
      sweep_.emplace(camera_, cameras_, patch_, camera_spacing_rad_, range, depth_max_layers_, depth_layer_parallax_px_,
                     DepthSweepCameras(depth_sweep_cameras_), 2, depth_aperture_);
      if (!reuse_depth) {
        depth_->depth_m.assign(kept_.size() * nkl, 0.0f);
        depth_->max_depth_m = range;
      }
    }
    std::vector<int64_t> layer_counts(sweep_ ? static_cast<size_t>(sweep_->layers()) : 0, 0);
    int64_t undecided_total = 0;
    ParallelFor(units, threads_, [&](int64_t unit) {
      const int64_t uv = uv_begin_ + unit;
      const int u = static_cast<int>(uv % g.nu()), v = static_cast<int>(uv / g.nu());
      // Direction cells left out (ResampleOptions::cell_mask) are neither swept nor interpolated.
      auto skipped = [&](int kl) {
        return lattice_.directions[static_cast<size_t>(kl)].empty() ||
               (!cell_mask_.empty() && !cell_mask_[static_cast<size_t>(kl * int64_t{g.nu()} * g.nv() + uv)]);
      };
      std::vector<double> sum(static_cast<size_t>(nkl) * channels_, 0.0), var(sum.size(), 0.0);
      std::vector<int64_t> covered(static_cast<size_t>(nkl), 0);
      std::vector<Eigen::Vector2d> mu;
      std::vector<int> ids;
      DirectionTriangulation tri(angular_);
      std::vector<std::pair<int, double>> share;  // camera, summed weight within one (k, l) cell
      std::vector<int64_t> depth_counts(sweep_ ? static_cast<size_t>(sweep_->layers()) : 0, 0);
      // Depth-aware: with 4^2 or more spatial points per cell, a full sweep
      // at 2 x 2 of them (the heads, first), and every other point chooses
      // among the layers its cell's heads chose (PatchMatch-like
      // propagation): the points' spacing is far below a tube's width, so
      // the depth at a point is one of its neighbours' but for a sliver.
      const int block = sweep_ && s >= 4 ? s / 2 : 1;
      std::vector<int> order;
      for (int pass = 0; pass < 2; ++pass) {
        for (int i = 0; i < s * s; ++i) {
          const bool head = (i % s) % block == 0 && (i / s) % block == 0;
          if (head == (pass == 0)) order.push_back(i);
        }
      }
      const int heads = (s / block) * (s / block);
      std::vector<int16_t> head_layer(block > 1 ? static_cast<size_t>(heads) * nkl : 0, -1);
      std::vector<int> candidates;
      std::vector<std::pair<Eigen::Vector2d, int>> coords;  // the cameras seeing a point, in triangulation coordinates
      std::vector<int> cell_layer(sweep_ ? static_cast<size_t>(nkl) : 0);  // per direction cell at one point
      std::vector<double> cell_depth(sweep_ ? static_cast<size_t>(nkl) : 0);
      int64_t undecided = 0;
      for (int rank = 0; rank < s * s; ++rank) {
        const int p_in_cell = order[static_cast<size_t>(rank)];
        const int64_t p = uv * s * s + p_in_cell;
        if (!Triangulate(p, tri, mu, ids, sweep_ ? &coords : nullptr)) continue;
        const Eigen::Vector3d point = lattice_.Point(patch_, u, v, p_in_cell % s, p_in_cell / s);
        std::fill(cell_layer.begin(), cell_layer.end(), kOutsideHull);
        std::fill(cell_depth.begin(), cell_depth.end(), 0.0);
        // The depth of every direction cell at this point first, so that a
        // cell whose window no two cameras see at any layer can take the
        // depth of the nearest direction that has one rather than the
        // patch plane's.
        if (sweep_) {
          for (int kl = 0; kl < nkl; ++kl) {
            if (skipped(kl)) continue;
            const int64_t slot = Slot(p) * nkl + kl;
            if (reuse_depth) {
              cell_depth[static_cast<size_t>(kl)] = depth_->depth_m[static_cast<size_t>(slot)];
              continue;
            }
            const std::vector<int>* among = nullptr;
            if (block > 1 && rank >= heads) {
              candidates.clear();
              for (int h = 0; h < heads; ++h) {
                const int layer = head_layer[static_cast<size_t>(h) * nkl + kl];
                if (layer >= 0 && std::find(candidates.begin(), candidates.end(), layer) == candidates.end()) {
                  candidates.push_back(layer);
                }
              }
              if (!candidates.empty()) among = &candidates;
            }
            cell_layer[static_cast<size_t>(kl)] = CellLayer(tri, point, kl, among, coords);
          }
          if (!reuse_depth) {
            for (int kl = 0; kl < nkl; ++kl) {
              int layer = cell_layer[static_cast<size_t>(kl)];
              if (layer == kOutsideHull || skipped(kl)) continue;
              if (layer == kAmbiguous) {
                layer = fill_depths_ ? NearestDecidedLayer(kl, cell_layer) : 0;
                ++undecided;
              }
              ++depth_counts[static_cast<size_t>(layer)];
              const float depth = static_cast<float>(sweep_->depth(layer));
              depth_->depth_m[static_cast<size_t>(Slot(p) * nkl + kl)] = depth;
              cell_depth[static_cast<size_t>(kl)] = depth;
              if (block > 1 && rank < heads) head_layer[static_cast<size_t>(rank) * nkl + kl] = static_cast<int16_t>(layer);
            }
          }
        }
        for (int kl = 0; kl < nkl; ++kl) {
          if (skipped(kl)) continue;
          const auto& dirs = lattice_.directions[static_cast<size_t>(kl)];
          share.clear();
          const double depth = sweep_ ? cell_depth[static_cast<size_t>(kl)] : 0.0;
          for (const Eigen::Vector2d& q : dirs) {
            std::array<int, 3> cam;
            std::array<double, 3> w;
            std::array<Eigen::Vector2d, 3> corner;
            if (!tri.Locate(q, cam, w, &corner)) continue;
            ++covered[static_cast<size_t>(kl)];
            if (depth > 0) {
              // Each camera where it sees the chosen depth along (P, q); a
              // camera that does not see that point (outside the patch or its
              // image) is left out and the others' weights renormalised; with
              // none left, the patch-plane values stand.
              const Eigen::Vector3d x = sweep_->PointAtDepth(point, Direction(q), depth);
              float val[3][kMaxChannels];
              double kept = 0;
              std::array<bool, 3> seen{};
              for (int i = 0; i < 3; ++i) {
                const size_t j = static_cast<size_t>(cam[i]);
                seen[i] = w[i] > 0 && sweep_->Sample(cameras_[j], depth_->images[j], x, val[i], nullptr);
                if (seen[i]) kept += w[i];
              }
              if (kept > 0) {
                for (int i = 0; i < 3; ++i) {
                  if (!seen[i]) continue;
                  const double wi = w[i] / kept;
                  for (int c = 0; c < channels_; ++c) sum[static_cast<size_t>(kl) * channels_ + c] += wi * val[i][c];
                  if (with_noise_) AddShare(share, cam[i], wi);
                }
                continue;
              }
            }
            if (nearest_) {
              // The corners are in the triangulation's angular coordinates.
              const Eigen::Vector2d qa = tri.Coordinates(q);
              int best = 0;
              for (int i = 1; i < 3; ++i) {
                if ((corner[i] - qa).squaredNorm() < (corner[best] - qa).squaredNorm()) best = i;
              }
              w = {0, 0, 0};
              w[best] = 1;
            }
            for (int i = 0; i < 3; ++i) {
              if (w[i] == 0) continue;
              const size_t o = Offset(cam[i], p) * channels_;
              for (int c = 0; c < channels_; ++c) sum[static_cast<size_t>(kl) * channels_ + c] += w[i] * value_[o + c];
              if (with_noise_) AddShare(share, cam[i], w[i]);
            }
          }
          if (with_noise_) {
            for (const auto& [j, a] : share) {
              const size_t o = Offset(j, p) * channels_;
              for (int c = 0; c < channels_; ++c) var[static_cast<size_t>(kl) * channels_ + c] += a * a * variance_[o + c];
            }
          }
        }
      }
      for (int kl = 0; kl < nkl; ++kl) {
        const auto& dirs = lattice_.directions[static_cast<size_t>(kl)];
        if (dirs.empty()) continue;
        const int64_t inside = int64_t{s} * s * static_cast<int64_t>(dirs.size());
        const int64_t n = covered[static_cast<size_t>(kl)];
        if (n == 0 || static_cast<double>(n) < kMinCoveredFraction * static_cast<double>(inside)) continue;
        const int64_t cell = out.Index(uv, kl);
        const double f = lattice_.disk_fraction[static_cast<size_t>(kl)];
        out.coverage[static_cast<size_t>(cell)] = 1;
        for (int c = 0; c < channels_; ++c) {
          out.radiance[static_cast<size_t>(c * cells + cell)] =
              static_cast<float>(sum[static_cast<size_t>(kl) * channels_ + c] / static_cast<double>(n) * f);
          if (with_noise_) {
            out.noise_variance[static_cast<size_t>(c * cells + cell)] =
                static_cast<float>(var[static_cast<size_t>(kl) * channels_ + c] / (static_cast<double>(n) * static_cast<double>(n)) * f * f);
          }
        }
      }
      const int64_t finished = done.fetch_add(1) + 1;
      std::lock_guard<std::mutex> lock(progress_mutex);
      for (size_t i = 0; i < depth_counts.size(); ++i) layer_counts[i] += depth_counts[i];
      undecided_total += undecided;
      if (progress) progress("cells", finished, units);
    });
    CountCells(lattice_, out);
    if (sweep_ && !reuse_depth) {
      out.summary.depth_undecided_pairs = undecided_total;
      SummarizeDepths(layer_counts, &out.summary);
      out.summary.depth_range_from_data = pilot_depth_m > 0;
      out.summary.depth_aperture = sweep_->aperture();
      out.summary.depth_sweep_cameras = sweep_->cameras();
      out.summary.camera_spacing_deg = camera_spacing_rad_ * 180.0 / M_PI;
    }
    return out;
  }

 private:
  // The unit direction leaving the patch with cosines mu (luminaire frame).
  Eigen::Vector3d Direction(const Eigen::Vector2d& mu) const {
    const double mz = std::sqrt(std::max(0.0, 1.0 - mu.squaredNorm()));
    return mu.x() * patch_.tangent + mu.y() * patch_.bitangent() + mz * patch_.normal;
  }

  static void AddShare(std::vector<std::pair<int, double>>& share, int camera, double w) {
    auto it = std::find_if(share.begin(), share.end(), [&](const auto& e) { return e.first == camera; });
    if (it == share.end()) share.emplace_back(camera, w);
    else it->second += w;
  }

  // CellLayer's verdicts besides a layer.
  static constexpr int kAmbiguous = -1;    // no layer at which two cameras see the window
  static constexpr int kOutsideHull = -2;  // the cell's mean direction is outside the cameras' hull

  // One depth layer per (spatial point, direction cell): the sweep at the
  // cell's mean direction (cell_direction_), among `among` if given.
  int CellLayer(const DirectionTriangulation& tri, const Eigen::Vector3d& point, int kl, const std::vector<int>* among,
                const std::vector<std::pair<Eigen::Vector2d, int>>& coords) const {
    const Eigen::Vector2d& mean = cell_direction_[static_cast<size_t>(kl)];
    std::array<int, 3> cam;
    std::array<double, 3> w;
    if (!tri.Locate(mean, cam, w)) return kOutsideHull;
    const SweepCameras sweep_cameras = NearestCameras(tri.Coordinates(mean), cam, coords, sweep_->cameras());
    const int layer = among == nullptr ? sweep_->ChooseLayer(point, Direction(mean), sweep_cameras, cameras_, depth_->images)
                      : among->size() == 1 ? among->front()
                                           : sweep_->ChooseAmong(point, Direction(mean), sweep_cameras, *among, cameras_, depth_->images);
    return layer < 0 ? kAmbiguous : layer;
  }

  // The layer of the direction cell nearest to cell kl (in mu) whose depth
  // the sweep decided at the same point; the patch plane if none did.
  int NearestDecidedLayer(int kl, const std::vector<int>& cell_layer) const {
    const Eigen::Vector2d& q = cell_direction_[static_cast<size_t>(kl)];
    int best = 0;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < cell_layer.size(); ++j) {
      if (cell_layer[j] < 0) continue;
      const double d2 = (cell_direction_[j] - q).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = cell_layer[j];
      }
    }
    return best;
  }

  // Per direction cell, the mean of its sub-sample directions: where the
  // sweep looks for the cell's depth (its sub-samples lie within a cell of
  // it, where the depth barely moves). Zero for cells outside the disk.
  std::vector<Eigen::Vector2d> CellDirections() const {
    std::vector<Eigen::Vector2d> out(lattice_.directions.size(), Eigen::Vector2d::Zero());
    for (size_t kl = 0; kl < out.size(); ++kl) {
      const auto& dirs = lattice_.directions[kl];
      if (dirs.empty()) continue;
      for (const Eigen::Vector2d& q : dirs) out[kl] += q;
      out[kl] /= static_cast<double>(dirs.size());
    }
    return out;
  }

  // The direction triangle's cameras, then the others nearest to q (in the
  // triangulation's coordinates), `count` in all if there are as many.
  static SweepCameras NearestCameras(const Eigen::Vector2d& q, const std::array<int, 3>& triangle,
                                     const std::vector<std::pair<Eigen::Vector2d, int>>& coords, int count) {
    SweepCameras cameras;
    for (int id : triangle) cameras.ids[static_cast<size_t>(cameras.count++)] = id;
    while (cameras.count < count) {
      int best = -1;
      double best_d2 = std::numeric_limits<double>::infinity();
      const auto held = cameras.ids.begin() + cameras.count;
      for (const auto& [c, id] : coords) {
        const double d2 = (c - q).squaredNorm();
        if (d2 < best_d2 && std::find(cameras.ids.begin(), held, id) == held) {
          best_d2 = d2;
          best = id;
        }
      }
      if (best < 0) break;
      cameras.ids[static_cast<size_t>(cameras.count++)] = best;
    }
    return cameras;
  }

  // The direction triangulation of the cameras that see lattice point p;
  // false if they span no triangle. `coords` (if not null) gets their
  // directions in the triangulation's coordinates.
  bool Triangulate(int64_t p, DirectionTriangulation& tri, std::vector<Eigen::Vector2d>& mu, std::vector<int>& ids,
                   std::vector<std::pair<Eigen::Vector2d, int>>* coords) const {
    mu.clear();
    ids.clear();
    for (size_t j = 0; j < cameras_.size(); ++j) {
      const Eigen::Vector2f& m = mu_[Offset(static_cast<int>(j), p)];
      if (std::isnan(m.x()) || std::isnan(value_[Offset(static_cast<int>(j), p) * channels_])) continue;
      mu.push_back(m.cast<double>());
      ids.push_back(static_cast<int>(j));
    }
    tri.Build(mu, ids);
    if (tri.triangles() == 0) return false;
    if (coords) {
      coords->clear();
      for (size_t i = 0; i < mu.size(); ++i) coords->emplace_back(tri.Coordinates(mu[i]), ids[i]);
    }
    return true;
  }

  // Calls visit(point, direction, cameras) for a sparse subset of rays:
  // every kPilotStride-th spatial cell along each axis (one point in it)
  // and every kPilotStride-th direction cell, with the kPilotCameras
  // cameras nearest in direction; returns what the visits return, in a
  // fixed order whatever the thread count (negative results are dropped).
  template <typename Visit>
  std::vector<double> PilotRays(Visit&& visit) const {
    const GridShape& g = lattice_.shape;
    const int s = lattice_.per_axis;
    const int nkl = g.nk() * g.nl();
    std::vector<std::vector<double>> results(static_cast<size_t>(g.nv()));
    ParallelFor(g.nv(), threads_, [&](int64_t v) {
      if (v % kPilotStride != 0) return;
      DirectionTriangulation tri(angular_);
      std::vector<Eigen::Vector2d> mu;
      std::vector<int> ids;
      std::vector<std::pair<Eigen::Vector2d, int>> coords;
      for (int u = 0; u < g.nu(); u += kPilotStride) {
        const int64_t p = (v * g.nu() + u) * s * s;
        if (!Triangulate(p, tri, mu, ids, &coords)) continue;
        const Eigen::Vector3d point = lattice_.Point(patch_, u, static_cast<int>(v), 0, 0);
        for (int kl = (u / kPilotStride + static_cast<int>(v) / kPilotStride) % kPilotStride; kl < nkl; kl += kPilotStride) {
          if (lattice_.directions[static_cast<size_t>(kl)].empty()) continue;
          const Eigen::Vector2d& mean = cell_direction_[static_cast<size_t>(kl)];
          std::array<int, 3> cam;
          std::array<double, 3> w;
          if (!tri.Locate(mean, cam, w)) continue;
          const double r = visit(point, Direction(mean), NearestCameras(tri.Coordinates(mean), cam, coords, kPilotCameras));
          if (r >= 0) results[static_cast<size_t>(v)].push_back(r);
        }
      }
    });
    std::vector<double> all;
    for (const auto& r : results) all.insert(all.end(), r.begin(), r.end());
    return all;
  }

  // The sweep's range from the images: a pilot sweep, counting a layer only
  // where all kPilotCameras cameras see the whole window through the patch
  // (deep layers seen by fewer cameras are where false matches live), and
  // the kPilotQuantile of the depths it chose, plus one layer. Layers beyond
  // the scene's depth only add ways to be wrong. The pilot starts at half the
  // patch's longer side, generous for a luminaire; where its quantile falls
  // in its deepest two layers the scene goes deeper (a room behind a
  // window), and the range doubles, up to kPilotDepthOfCameras times the
  // cameras' distance.
  double PilotDepthRange() const {
    const double cameras_away = MedianCameraDistance(cameras_, patch_);
    double range = 0.5 * std::max(patch_.width_m, patch_.height_m);
    for (;;) {
      const DepthSweep pilot(camera_, cameras_, patch_, camera_spacing_rad_, range, depth_max_layers_, kPilotLayerParallaxPx,
                             kPilotCameras, kPilotCameras, true);
      std::vector<double> layers = PilotRays([&](const Eigen::Vector3d& p, const Eigen::Vector3d& d, const SweepCameras& c) {
        return static_cast<double>(pilot.ChooseLayer(p, d, c, cameras_, depth_->images));
      });
      if (layers.empty()) return pilot.depth(1);
      const size_t at = std::min(layers.size() - 1, static_cast<size_t>(kPilotQuantile * static_cast<double>(layers.size())));
      std::nth_element(layers.begin(), layers.begin() + static_cast<std::ptrdiff_t>(at), layers.end());
      const int chosen = static_cast<int>(layers[at]);
      if (chosen < pilot.layers() - 2 || 2 * range > kPilotDepthOfCameras * cameras_away) {
        return pilot.depth(std::min(chosen + 1, pilot.layers() - 1));
      }
      range *= 2;
    }
  }

  void KeepPoints(bool pilot) {
    const GridShape& g = lattice_.shape;
    const int64_t per_cell = int64_t{lattice_.per_axis} * lattice_.per_axis;
    slot_.assign(static_cast<size_t>(points_), -1);
    for (int64_t v = 0; v < g.nv(); ++v) {
      for (int64_t u = 0; u < g.nu(); ++u) {
        const int64_t uv = v * g.nu() + u;
        const bool in_block = uv >= uv_begin_ && uv < uv_end_;
        const bool pilot_point = pilot && u % kPilotStride == 0 && v % kPilotStride == 0;
        for (int64_t i = 0; i < (in_block ? per_cell : pilot_point ? 1 : 0); ++i) {
          slot_[static_cast<size_t>(uv * per_cell + i)] = static_cast<int64_t>(kept_.size());
          kept_.push_back(uv * per_cell + i);
        }
      }
    }
  }
  int64_t Slot(int64_t p) const { return slot_[static_cast<size_t>(p)]; }
  size_t Offset(int camera, int64_t p) const {
    return static_cast<size_t>(camera) * kept_.size() + static_cast<size_t>(Slot(p));
  }

  void SummarizeDepths(const std::vector<int64_t>& counts, ResampleSummary* summary) const {
    summary->depth_layer_counts = counts;
    summary->depth_layer_m.clear();
    for (int i = 0; i < sweep_->layers(); ++i) summary->depth_layer_m.push_back(sweep_->depth(i));
    SummarizeDepthCounts(*summary);
  }

  bool nearest_;
  std::shared_ptr<DepthStore> depth_;  // images and chosen depths (depth-aware only)
  // Depth-aware interpolation: the pilot's cameras (the sweep's are
  // ResampleOptions::depth_sweep_cameras; before 4^2 spatial points and the
  // depth fill, six instead of three measured 12.6 % against 12.9 % on the
  // lamp, today 8.81 % against 10.06 %: docs/resample.md).
  static constexpr int kPilotCameras = 6;
  static constexpr int kPilotStride = 2;
  // The pilot needs only the range: its layers one pixel of parallax apart
  // on the normal, four times fewer than the sweep's default.
  static constexpr double kPilotLayerParallaxPx = 1.0;
  static constexpr double kPilotQuantile = 0.97;
  // Measured on the room (walls 1.5 to 3 m behind its window, cameras 1.5 m
  // away, 160 positions, 256-sample truth): 37.96 % relative RMS with the
  // range stopped at 0.5 m, 13.37 % with it found at 2.35 m.
  static constexpr double kPilotDepthOfCameras = 4.0;
  bool depth_wanted_ = false;
  double depth_max_m_ = 0;
  int depth_max_layers_ = 64;
  double depth_layer_parallax_px_ = kDefaultLayerParallaxPx;
  bool depth_aperture_ = true;
  bool fill_depths_ = true;
  int depth_sweep_cameras_ = 0;  // ResampleOptions::depth_sweep_cameras
  double camera_spacing_rad_ = 0;
  std::optional<DepthSweep> sweep_;  // made in Finish, once the range is known
  std::vector<Eigen::Vector2d> cell_direction_;  // per (k, l) cell: CellDirections()
  bool angular_;  // triangulate in angular coordinates
  acquisition::CameraIntrinsics camera_;
  std::vector<CameraView> cameras_;
  Patch patch_;
  const SampleLattice& lattice_;
  Visibility visibility_;
  int channels_;
  bool with_noise_;
  int threads_;
  int64_t points_;
  // The spatial cells v * Nu + u in [uv_begin_, uv_end_) are resampled
  // (ResampleOptions::uv_begin, uv_end); the lattice points kept are theirs,
  // plus the pilot sweep's outside them (it spans the whole patch), and
  // slot_ gives each lattice point's place among kept_ (-1: not kept).
  int64_t uv_begin_ = 0, uv_end_ = 0;
  std::vector<uint8_t> cell_mask_;  // ResampleOptions::cell_mask: empty, or 0 for the cells left out
  std::vector<int64_t> kept_, slot_;
  // Per camera and kept point: the radiance and variance per channel (NaN:
  // not seen or no usable pixel), and the direction's cosines.
  std::vector<float> value_, variance_;
  std::vector<Eigen::Vector2f> mu_;
};

// ---- Splatting and pull-push ----

class SplatEngine : public Engine {
 public:
  SplatEngine(const ResampleOptions& options, const calibration::Calibration& calibration,
              const std::vector<CameraView>& cameras, const Patch& patch, const SampleLattice& lattice, int channels,
              bool with_noise, int threads)
      : calibration_(calibration),
        cameras_(cameras),
        patch_(patch),
        lattice_(lattice),
        channels_(channels),
        with_noise_(with_noise),
        threads_(threads),
        angular_first_(options.pull_push_angular_first),
        angular_(options.angular_triangulation) {
    const acquisition::CameraIntrinsics& cam = calibration.camera;
    const int w = cam.width_px, h = cam.height_px;
    rays_.resize(static_cast<size_t>(w) * h);
    ParallelFor(h, threads_, [&](int64_t y) {
      for (int x = 0; x < w; ++x) {
        rays_[static_cast<size_t>(y) * w + x] = cam.Unproject(Eigen::Vector2d(x, static_cast<double>(y)));
      }
    });
    const int64_t cells = lattice.shape.samples();
    weight_.assign(static_cast<size_t>(cells), 0.0);
    sum_.assign(static_cast<size_t>(cells) * channels_, 0.0);
    if (with_noise_) var_.assign(sum_.size(), 0.0);
  }

  void AddPosition(int camera, const RadianceImage& image) override {
    const CameraView& view = cameras_[static_cast<size_t>(camera)];
    const GridShape& g = lattice_.shape;
    const int w = image.width, h = image.height;
    const Eigen::Matrix3d luminaire_from_camera = view.camera_from_luminaire.rotation.transpose();
    const Eigen::Vector3d& o = view.centre;
    const Eigen::Vector3d T = patch_.tangent, B = patch_.bitangent(), N = patch_.normal;
    // Continuous grid coordinates (cell centres at integers) of every pixel's ray.
    std::vector<Eigen::Vector4f> at(static_cast<size_t>(w) * h, Eigen::Vector4f::Constant(kNaN));
    ParallelFor(h, threads_, [&](int64_t y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        bool valid = true;
        for (int c = 0; c < channels_ && valid; ++c) valid = image.Valid(c, x, static_cast<int>(y));
        if (!valid) continue;
        const Eigen::Vector3d dir = luminaire_from_camera * rays_[i];
        const double dn = dir.dot(N);
        if (!(dn < 0.0)) continue;  // the light must leave the patch towards the camera: d = -dir, d . N > 0
        const double t = (patch_.origin - o).dot(N) / dn;
        if (!(t > 0.0)) continue;
        const Eigen::Vector3d q = o + t * dir - patch_.origin;
        const double uu = q.dot(T) / patch_.width_m, vv = q.dot(B) / patch_.height_m;
        if (!(uu >= 0.0 && uu < 1.0 && vv >= 0.0 && vv < 1.0)) continue;
        const double kappa = KappaFromMu(-dir.dot(T)), lambda = KappaFromMu(-dir.dot(B));
        at[i] = Eigen::Vector4f(static_cast<float>(uu * g.nu() - 0.5), static_cast<float>(vv * g.nv() - 0.5),
                                static_cast<float>(kappa * g.nk() - 0.5), static_cast<float>(lambda * g.nl() - 0.5));
      }
    });
    // Pixels by the lower v row of their tent (-1 .. Nv - 1), in pixel order.
    const int rows = g.nv() + 1;
    std::vector<int64_t> start(static_cast<size_t>(rows) + 1, 0);
    std::vector<int> row_of(at.size(), -2);
    for (size_t i = 0; i < at.size(); ++i) {
      if (std::isnan(at[i].x())) continue;
      row_of[i] = static_cast<int>(std::floor(at[i].y()));
      ++start[static_cast<size_t>(row_of[i] + 1) + 1];
    }
    for (int r = 0; r < rows; ++r) start[static_cast<size_t>(r) + 1] += start[static_cast<size_t>(r)];
    std::vector<int> order(static_cast<size_t>(start.back()));
    {
      std::vector<int64_t> fill(start.begin(), start.end() - 1);
      for (size_t i = 0; i < at.size(); ++i) {
        if (row_of[i] >= -1) order[static_cast<size_t>(fill[static_cast<size_t>(row_of[i] + 1)]++)] = static_cast<int>(i);
      }
    }
    const int64_t plane = int64_t{w} * h;
    // Each output row v is written by one thread: its pixels are those whose
    // tent's lower row is v (weight 1 - fv) or v - 1 (weight fv).
    ParallelFor(g.nv(), threads_, [&](int64_t v) {
      for (int lower : {static_cast<int>(v), static_cast<int>(v) - 1}) {
        if (lower < -1) continue;
        const size_t r = static_cast<size_t>(lower + 1);
        for (int64_t j = start[r]; j < start[r + 1]; ++j) {
          const int i = order[static_cast<size_t>(j)];
          const Eigen::Vector4f& a = at[static_cast<size_t>(i)];
          const double fv = a.y() - std::floor(a.y());
          const double wv = lower == v ? 1.0 - fv : fv;
          if (wv == 0.0) continue;
          const int u0 = static_cast<int>(std::floor(a.x())), k0 = static_cast<int>(std::floor(a.z())),
                    l0 = static_cast<int>(std::floor(a.w()));
          const double fu = double(a.x()) - u0, fk = double(a.z()) - k0, fl = double(a.w()) - l0;
          float value[kMaxChannels], variance[kMaxChannels];
          for (int c = 0; c < channels_; ++c) {
            value[c] = image.radiance[static_cast<size_t>(c * plane + i)];
            variance[c] = image.variance[static_cast<size_t>(c * plane + i)];
          }
          for (int dl = 0; dl < 2; ++dl) {
            const double wl = dl ? fl : 1.0 - fl;
            const int l = std::clamp(l0 + dl, 0, g.nl() - 1);
            for (int dk = 0; dk < 2; ++dk) {
              const double wk = dk ? fk : 1.0 - fk;
              const int k = std::clamp(k0 + dk, 0, g.nk() - 1);
              for (int du = 0; du < 2; ++du) {
                const double wu = du ? fu : 1.0 - fu;
                const double wt = wv * wl * wk * wu;
                if (wt == 0.0) continue;
                const int u = std::clamp(u0 + du, 0, g.nu() - 1);
                const int64_t cell = g.Index(u, static_cast<int>(v), k, l);
                weight_[static_cast<size_t>(cell)] += wt;
                for (int c = 0; c < channels_; ++c) {
                  sum_[static_cast<size_t>(cell) * channels_ + c] += wt * value[c];
                  if (with_noise_) var_[static_cast<size_t>(cell) * channels_ + c] += wt * wt * variance[c];
                }
              }
            }
          }
        }
      }
    });
  }

  ResampledBlock Finish(const ResampleProgress& progress) override {
    const GridShape& g = lattice_.shape;
    const int64_t cells = g.samples();
    // Level 0: the kernel-weighted means.
    Level base;
    base.shape = g;
    base.w.assign(weight_.begin(), weight_.end());
    base.x.assign(sum_.size(), 0.0);
    base.var.assign(sum_.size(), 0.0);
    for (int64_t i = 0; i < cells; ++i) {
      const double wt = weight_[static_cast<size_t>(i)];
      if (wt <= 0) continue;
      for (int c = 0; c < channels_; ++c) {
        const size_t o = static_cast<size_t>(i) * channels_ + c;
        base.x[o] = sum_[o] / wt;
        if (with_noise_) base.var[o] = var_[o] / (wt * wt);
      }
    }
    PullPush(base);
    if (progress) progress("pull-push", 1, 1);
    const std::vector<float> hull = HullCoverage(angular_, calibration_, cameras_, patch_, lattice_, threads_);
    // The whole grid (splatting refuses blocks): the block's order is the grid's.
    ResampledBlock out = EmptyBlock(g, channels_, 0, int64_t{g.nu()} * g.nv());
    for (int64_t i = 0; i < cells; ++i) {
      const int k = static_cast<int>((i / (int64_t{g.nu()} * g.nv())) % g.nk());
      const int l = static_cast<int>(i / (int64_t{g.nu()} * g.nv() * g.nk()));
      const double f = lattice_.disk_fraction[static_cast<size_t>(l) * g.nk() + k];
      if (f <= 0 || hull[static_cast<size_t>(i)] < kMinCoveredFraction) continue;
      out.coverage[static_cast<size_t>(i)] = 1;
      for (int c = 0; c < channels_; ++c) {
        const size_t o = static_cast<size_t>(i) * channels_ + c;
        out.radiance[static_cast<size_t>(c * cells + i)] = static_cast<float>(base.x[o] * f);
        out.noise_variance[static_cast<size_t>(c * cells + i)] = static_cast<float>(base.var[o] * f * f);
      }
    }
    CountCells(lattice_, out);
    return out;
  }

 private:
  struct Level {
    GridShape shape;
    std::vector<double> w;         // per cell
    std::vector<double> x, var;    // per cell and channel (channel fastest)
    std::array<bool, kNumAxes> halved_from_finer{};  // axes halved from the level below
  };

  // Pull-push (Gortler et al. 1996, 3.2) with a box filter: pull sums the
  // children's clamped weights min(w, 1) and averages their values with
  // them; push blends each cell with its parent, x = w' x + (1 - w') x_parent,
  // w' = min(w, 1). Variances follow the same linear maps, squared.
  void PullPush(Level& base) const {
    std::vector<Level> levels;
    levels.push_back(std::move(base));
    while (levels.back().shape.samples() > 1) {
      const Level& f = levels.back();
      std::array<bool, kNumAxes> halve{};
      const bool angular_left = f.shape.nk() > 1 || f.shape.nl() > 1;
      for (int a = 0; a < kNumAxes; ++a) {
        const bool angular = a == kAxisKappa || a == kAxisLambda;
        halve[a] = f.shape.size[a] > 1 && (!angular_first_ || angular == angular_left);
      }
      Level c;
      for (int a = 0; a < kNumAxes; ++a) c.shape.size[a] = halve[a] ? f.shape.size[a] / 2 : f.shape.size[a];
      const int64_t n = c.shape.samples();
      c.w.assign(static_cast<size_t>(n), 0.0);
      c.x.assign(static_cast<size_t>(n) * channels_, 0.0);
      c.var.assign(c.x.size(), 0.0);
      ParallelFor(n, threads_, [&](int64_t i) {
        const std::array<int, 4> at = Coordinates(c.shape, i);
        double wsum = 0;
        ForChildren(f.shape, at, halve, [&](int64_t child) {
          const double wc = std::min(f.w[static_cast<size_t>(child)], 1.0);
          if (wc <= 0) return;
          wsum += wc;
          for (int ch = 0; ch < channels_; ++ch) {
            c.x[static_cast<size_t>(i) * channels_ + ch] += wc * f.x[static_cast<size_t>(child) * channels_ + ch];
            c.var[static_cast<size_t>(i) * channels_ + ch] +=
                wc * wc * f.var[static_cast<size_t>(child) * channels_ + ch];
          }
        });
        c.w[static_cast<size_t>(i)] = wsum;
        if (wsum > 0) {
          for (int ch = 0; ch < channels_; ++ch) {
            c.x[static_cast<size_t>(i) * channels_ + ch] /= wsum;
            c.var[static_cast<size_t>(i) * channels_ + ch] /= wsum * wsum;
          }
        }
      });
      c.halved_from_finer = halve;
      levels.push_back(std::move(c));
    }
    for (size_t r = levels.size() - 1; r-- > 0;) {
      Level& f = levels[r];
      const Level& c = levels[r + 1];
      const std::array<bool, kNumAxes>& halve = c.halved_from_finer;
      ParallelFor(f.shape.samples(), threads_, [&](int64_t i) {
        std::array<int, 4> at = Coordinates(f.shape, i);
        for (int a = 0; a < kNumAxes; ++a) {
          if (halve[a]) at[a] /= 2;
        }
        const int64_t parent = c.shape.Index(at[0], at[1], at[2], at[3]);
        const double wf = std::min(f.w[static_cast<size_t>(i)], 1.0);
        if (wf >= 1.0) return;
        for (int ch = 0; ch < channels_; ++ch) {
          const size_t o = static_cast<size_t>(i) * channels_ + ch, po = static_cast<size_t>(parent) * channels_ + ch;
          f.x[o] = wf * f.x[o] + (1 - wf) * c.x[po];
          f.var[o] = wf * wf * f.var[o] + (1 - wf) * (1 - wf) * c.var[po];
        }
      });
    }
    base = std::move(levels[0]);
  }

  static std::array<int, 4> Coordinates(const GridShape& s, int64_t i) {
    std::array<int, 4> at;
    for (int a = 0; a < kNumAxes; ++a) {
      at[a] = static_cast<int>(i % s.size[a]);
      i /= s.size[a];
    }
    return at;
  }

  template <typename F>
  static void ForChildren(const GridShape& fine, const std::array<int, 4>& parent, const std::array<bool, 4>& halve,
                          F&& f) {
    for (int dl = 0; dl < (halve[3] ? 2 : 1); ++dl) {
      for (int dk = 0; dk < (halve[2] ? 2 : 1); ++dk) {
        for (int dv = 0; dv < (halve[1] ? 2 : 1); ++dv) {
          for (int du = 0; du < (halve[0] ? 2 : 1); ++du) {
            const int u = halve[0] ? 2 * parent[0] + du : parent[0];
            const int v = halve[1] ? 2 * parent[1] + dv : parent[1];
            const int k = halve[2] ? 2 * parent[2] + dk : parent[2];
            const int l = halve[3] ? 2 * parent[3] + dl : parent[3];
            f(fine.Index(u, v, k, l));
          }
        }
      }
    }
  }

  const calibration::Calibration& calibration_;
  std::vector<CameraView> cameras_;
  Patch patch_;
  const SampleLattice& lattice_;
  int channels_;
  bool with_noise_;
  int threads_;
  bool angular_first_;
  bool angular_;  // the hull's triangulation in angular coordinates
  std::vector<Eigen::Vector3d> rays_;  // per pixel, camera frame
  std::vector<double> weight_, sum_, var_;
};

}  // namespace

bool Bilinear(const RadianceImage& image, const Eigen::Vector2d& px, float* value, float* variance) {
  return BilinearLookup(image, px, [&](size_t o) { return image.radiance[o]; },
                        [&](size_t o) { return image.variance[o]; }, value, variance);
}

std::vector<float> HullCoverage(bool angular_triangulation, const calibration::Calibration& calibration, const std::vector<CameraView>& cameras,
                                const Patch& patch, const SampleLattice& lattice, int threads) {
  const GridShape& g = lattice.shape;
  const int s = lattice.per_axis;
  const int nkl = g.nk() * g.nl();
  std::vector<float> out(static_cast<size_t>(g.samples()), 0.0f);
  const Visibility visibility(calibration.camera, patch);
  ParallelFor(int64_t{g.nu()} * g.nv(), threads, [&](int64_t uv) {
    const int u = static_cast<int>(uv % g.nu()), v = static_cast<int>(uv / g.nu());
    std::vector<int64_t> covered(static_cast<size_t>(nkl), 0);
    std::vector<Eigen::Vector2d> mu;
    std::vector<int> ids;
    DirectionTriangulation tri(angular_triangulation);
    for (int b = 0; b < s; ++b) {
      for (int a = 0; a < s; ++a) {
        const Eigen::Vector3d p = lattice.Point(patch, u, v, a, b);
        mu.clear();
        ids.clear();
        for (size_t j = 0; j < cameras.size(); ++j) {
          Eigen::Vector2d m;
          if (visibility.Sees(cameras[j], p, nullptr, &m)) {
            mu.push_back(m);
            ids.push_back(static_cast<int>(j));
          }
        }
        tri.Build(mu, ids);
        for (int kl = 0; kl < nkl; ++kl) {
          for (const Eigen::Vector2d& q : lattice.directions[static_cast<size_t>(kl)]) {
            std::array<int, 3> id;
            std::array<double, 3> w;
            covered[static_cast<size_t>(kl)] += tri.Locate(q, id, w);
          }
        }
      }
    }
    for (int kl = 0; kl < nkl; ++kl) {
      const size_t n = lattice.directions[static_cast<size_t>(kl)].size();
      if (n == 0) continue;
      out[static_cast<size_t>(g.Index(u, v, kl % g.nk(), kl / g.nk()))] =
          static_cast<float>(double(covered[static_cast<size_t>(kl)]) / (double(n) * s * s));
    }
  });
  return out;
}

std::unique_ptr<Engine> MakeEngine(const ResampleOptions& options, const calibration::Calibration& calibration,
                                   const std::vector<CameraView>& cameras, const Patch& patch,
                                   const SampleLattice& lattice, int channels, bool with_noise, int threads,
                                   std::shared_ptr<DepthStore> images) {
  if (options.method == Method::kSplat) {
    return std::make_unique<SplatEngine>(options, calibration, cameras, patch, lattice, channels, with_noise, threads);
  }
  return std::make_unique<InterpolationEngine>(options, calibration, cameras, patch, lattice, channels, with_noise,
                                               threads, std::move(images));
}

}  // namespace nfp::resample::internal
