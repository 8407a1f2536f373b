// The grid a capture supports: from the cameras' spacing, their pixels'
// footprint on the patch and the depth the light comes from, the finest
// (u, v, kappa, lambda) grid whose cells the capture's samples resolve
// (docs/resample.md, "The grid the capture supports").
//
// Spatial: a cell needs at least one pixel footprint f = D / fx (D the
// camera's distance to the patch centre, median over the used cameras):
// N_u <= W / f, N_v <= H / f.
// Angular: a direction cell spans 2 / N radians at the disk's centre (the
// Nusselt map, docs/design.md). Two routes resolve directions:
//   - the cameras themselves, one per direction: 2 / N >= the median angle
//     between neighbouring cameras seen from the patch centre;
//   - with depth-aware resampling, light from a depth z behind the patch:
//     directions delta apart meet that depth z * delta apart, resolved by the
//     images if z * delta >= f, so 2 / N >= f / z (z the median depth the
//     images chose; 0, and so no such route, for patch-plane methods).
// The finer of the two, each axis rounded down to a power of two. These are
// sampling limits, not guarantees of accuracy: docs/resample.md measures
// error against grid on the test scenes.
#pragma once

#include <cstdint>
#include <string>

#include "nfp/calibration/calibration.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::resample {

struct CaptureSampling {
  int cameras = 0;                // used positions
  double camera_spacing_rad = 0;  // median angle to the nearest other camera, seen from the patch centre
  double pixel_footprint_m = 0;   // median D / fx over the used cameras
};

// From the used positions of `calibration` (their camera centres) and its
// intrinsics. Throws nfp::Error with fewer than two used positions.
CaptureSampling MeasureCaptureSampling(const calibration::Calibration& calibration, const Patch& patch);

struct GridSupport {
  GridShape finest{{1, 1, 1, 1}};
  CaptureSampling sampling;
  double depth_m = 0;              // the depth it assumed (0: patch plane)
  bool angular_from_depth = false; // the angular limit is the pixels at depth, not the camera spacing
};

// The finest grid `sampling` supports on `patch` for light from `depth_m`
// behind it (0 for the patch-plane methods).
GridSupport SupportedGrid(const CaptureSampling& sampling, const Patch& patch, double depth_m);

// `grid` halved until it has at most `max_cells` cells: the pair (spatial or
// angular) with more cells first, spatial on a tie (cheaper to resample, and
// on the test scenes 32x32x16x16 and 16x16x32x32 are as accurate), within the
// pair the axis with the smaller cells (metres on `patch`). Never below 1.
GridShape CapGrid(GridShape grid, int64_t max_cells, const Patch& patch);

// The axes of `requested` finer than `support` allows, in words ("kappa,
// lambda: 32 asked, 8 supported"), or "" if none.
std::string FinerThanSupported(const GridShape& requested, const GridSupport& support);

}  // namespace nfp::resample
