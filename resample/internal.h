// Internals of resampling shared by its methods (see nfp/resample/resample.h).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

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

// The sub-sample lattice: per (u, v) cell per_axis^2 spatial points at the
// strata midpoints; per (k, l) cell the direction sub-samples (mu_x, mu_y)
// inside the disk and the inside fraction.
struct SampleLattice {
  SampleLattice(const GridShape& grid, int s);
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

// One resampling under one calibration, fed the positions in order.
class Engine {
 public:
  virtual ~Engine() = default;
  // `camera` indexes the CameraView list the engine was made with.
  virtual void AddPosition(int camera, const RadianceImage& image) = 0;
  // Radiance, noise variance (if made with_noise), coverage and the summary's
  // cell counts. calibration_variance is left empty.
  virtual ResampledLightField Finish(const ResampleProgress& progress) = 0;
};

std::unique_ptr<Engine> MakeEngine(const ResampleOptions& options, const calibration::Calibration& calibration,
                                   const std::vector<CameraView>& cameras, const Patch& patch,
                                   const SampleLattice& lattice, int channels, bool with_noise, int threads);

// The hull coverage of the sub-samples of every (k, l) cell at every (u, v)
// cell, from geometry alone (cameras that see each spatial sub-sample point):
// the fraction, in grid order (channel-less).
std::vector<float> HullCoverage(bool angular_triangulation, const calibration::Calibration& calibration, const std::vector<CameraView>& cameras,
                                const Patch& patch, const SampleLattice& lattice, int threads);

}  // namespace nfp::resample::internal
