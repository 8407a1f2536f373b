// The grid a capture supports: how many cells its pixels can measure
// (docs/resample.md, "The grid the capture supports").
//
// Every pixel that sees the patch measures one ray, one point and one
// direction of L(u, v, kappa, lambda). The capture holds
// R = sum over the used cameras in front of the patch of W H cos(theta) / f^2
// such rays, f = D / fx the camera's pixel footprint at its distance D and
// theta its angle from the patch normal (the patch's foreshortened area in
// pixels). A grid with more cells than R has cells no ray falls in: they are
// interpolated, not measured. Spatially, a cell narrower than the median
// footprint is below what any camera resolves.
//
// The finest supported grid: spatial axes at one median footprint per cell
// (N_u <= W / f, N_v <= H / f), then halved with the direction axes by
// CapGrid's rule until the grid has at most R cells. It is a sampling limit,
// not an accuracy guarantee: docs/resample.md measures error against grid on
// the test scenes (there, every refinement up to 32^4 still brought the
// result closer to the finest truth, direction axes as much as spatial ones).
#pragma once

#include <cstdint>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "nfp/calibration/calibration.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::resample {

// The camera spacing: the median over `directions` (unit vectors, cameras
// seen from one point) of the angle to the nearest other one, radians; 0 for
// fewer than two. The depth sweep spaces its layers by it too.
double MedianNearestAngle(const std::vector<Eigen::Vector3d>& directions);

struct CaptureSampling {
  int cameras = 0;                // used positions in front of the patch
  double camera_spacing_rad = 0;  // median angle to the nearest other camera, seen from the patch centre
  double pixel_footprint_m = 0;   // median D / fx over those cameras
  double rays = 0;                // R: pixels that see the patch, over all of them
};

// From the used positions of `calibration` (their camera centres) and its
// intrinsics (the spacing is 0 for a single camera). Throws nfp::Error when
// no used position is in front of the patch.
CaptureSampling MeasureCaptureSampling(const calibration::Calibration& calibration, const Patch& patch);

struct GridSupport {
  GridShape finest{{1, 1, 1, 1}};
  CaptureSampling sampling;
};

// The finest grid `sampling` supports on `patch` (the header comment).
GridSupport SupportedGrid(const CaptureSampling& sampling, const Patch& patch);

// `grid` halved until it has at most `max_cells` cells: the pair (spatial or
// angular) with more cells first, spatial on a tie (on the test scenes
// 32x32x16x16 and 16x16x32x32 are as accurate, and fewer spatial cells are
// cheaper to resample), within the pair the axis with the smaller cells
// (metres on `patch`; kappa before lambda). Never below 1 per axis.
GridShape CapGrid(GridShape grid, int64_t max_cells, const Patch& patch);

// The axes of `requested` finer than `support` allows, in words ("kappa
// 32 asked, 8 supported, ..."), or "" if none; a request with more cells
// than the capture has rays is named as such.
std::string FinerThanSupported(const GridShape& requested, const GridSupport& support);

}  // namespace nfp::resample
