// The grid a capture supports (grid_support.h has the rules).
#include "nfp/resample/grid_support.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::resample {
namespace {

double Median(std::vector<double> v) {
  NFP_CHECK(!v.empty());
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

// The largest power of two at most x, within [lo, 2^kMaxAxisLog2].
int PowerOfTwoAtMost(double x, int lo) {
  int n = lo;
  while (n < (1 << kMaxAxisLog2) && 2.0 * n <= x) n *= 2;
  return n;
}

}  // namespace

double MedianNearestAngle(const std::vector<Eigen::Vector3d>& directions) {
  if (directions.size() < 2) return 0.0;
  std::vector<double> nearest;
  for (size_t i = 0; i < directions.size(); ++i) {
    double best = M_PI;
    for (size_t j = 0; j < directions.size(); ++j) {
      if (j != i) best = std::min(best, std::acos(std::clamp(directions[i].dot(directions[j]), -1.0, 1.0)));
    }
    nearest.push_back(best);
  }
  return Median(nearest);
}

CaptureSampling MeasureCaptureSampling(const calibration::Calibration& calibration, const Patch& patch) {
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> footprint;
  double rays = 0;
  for (const calibration::PositionCalibration& p : calibration.positions) {
    if (!p.used) continue;
    const Eigen::Vector3d to_camera = p.camera_from_luminaire.Inverse().translation - centre;
    const double cos_theta = to_camera.normalized().dot(patch.normal);
    if (cos_theta <= 0) continue;  // behind the patch: it sees none of it
    const double f = to_camera.norm() / calibration.camera.fx;
    dirs.push_back(to_camera.normalized());
    footprint.push_back(f);
    rays += patch.area_m2() * cos_theta / (f * f);
  }
  if (dirs.empty()) {
    throw Error({.field = "positions", .value = "none in front of the patch",
                 .rule = "the grid a capture supports needs a calibrated position that sees the patch"});
  }
  return {.cameras = static_cast<int>(dirs.size()), .camera_spacing_rad = MedianNearestAngle(dirs),
          .pixel_footprint_m = Median(footprint), .rays = rays};
}

GridSupport SupportedGrid(const CaptureSampling& sampling, const Patch& patch) {
  NFP_CHECK(sampling.pixel_footprint_m > 0);
  const double f = sampling.pixel_footprint_m;
  constexpr int kMaxAxis = 1 << kMaxAxisLog2;
  const GridShape start{{PowerOfTwoAtMost(patch.width_m / f, 1), PowerOfTwoAtMost(patch.height_m / f, 1), kMaxAxis, kMaxAxis}};
  const double cells = std::clamp(sampling.rays, 1.0, static_cast<double>(int64_t{1} << 62));
  return {.finest = CapGrid(start, static_cast<int64_t>(cells), patch), .sampling = sampling};
}

GridShape CapGrid(GridShape grid, int64_t max_cells, const Patch& patch) {
  NFP_CHECK(max_cells >= 1);
  while (grid.samples() > max_cells) {
    const int64_t spatial = int64_t{grid.nu()} * grid.nv(), angular = int64_t{grid.nk()} * grid.nl();
    if ((spatial >= angular && spatial > 1) || angular == 1) {
      // The axis with the smaller cells: a 2:1 patch keeps twice the cells along its length.
      const bool u_finer = patch.width_m / grid.nu() <= patch.height_m / grid.nv();
      grid.size[u_finer && grid.nu() > 1 ? kAxisU : kAxisV] /= 2;
    } else {
      grid.size[grid.nk() >= grid.nl() ? kAxisKappa : kAxisLambda] /= 2;
    }
  }
  return grid;
}

std::string FinerThanSupported(const GridShape& requested, const GridSupport& support) {
  static const char* const kNames[] = {"u", "v", "kappa", "lambda"};
  constexpr size_t grid_axes = kNumAxes;
  std::string out;
  for (size_t a = 0; a < grid_axes; ++a) {
    if (requested.size[a] <= support.finest.size[a]) continue;
    if (!out.empty()) out += ", ";
    out += std::string(kNames[a]) + " " + std::to_string(requested.size[a]) + " asked, " +
           std::to_string(support.finest.size[a]) + " supported";
  }
  if (static_cast<double>(requested.samples()) > support.sampling.rays) {
    out += std::string(out.empty() ? "" : "; ") + std::to_string(requested.samples()) + " cells for " +
           std::to_string(static_cast<int64_t>(support.sampling.rays)) + " pixel rays";
  }
  return out;
}

}  // namespace nfp::resample
