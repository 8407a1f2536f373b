// The true light field of a scene over one reference patch.
//
// Each cell (u, v, kappa, lambda) of the grid holds the average of the
// radiance L leaving the patch over the cell (the box filter of DESIGN.md),
// estimated from stratified, jittered sub-samples of all four coordinates.
// Sub-samples outside the direction disk count as zero, so cells cut by the
// rim average over their inside part. This is the ground truth that captures
// are measured against; it is deterministic for a seed whatever the thread
// count.
#pragma once

#include <cstdint>
#include <functional>

#include "nfp/acquisition/scene.h"
#include "nfp/acquisition/tracer.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::acquisition {

struct TruthOptions {
  int samples_per_axis = 2;  // stratified sub-samples per cell per axis (s^4 per cell), in [1, 16]
  uint64_t seed = 1;
  int threads = 0;           // 0: std::thread::hardware_concurrency()
  TracerOptions tracer;
  // Throws nfp::Error naming the field out of range.
  void Validate() const;
};

struct TruthSummary {
  uint64_t rays = 0;           // every ray traced (primary, bounce, shadow)
  uint64_t samples = 0;        // sub-samples inside the direction disk
  double seconds = 0.0;        // wall time
  double rays_per_second = 0.0;
  int threads = 0;
  bool used_bvh = false;
  bool used_nee = false;
  int max_bounces = 0;
};

// Called from one thread at a time with the fraction of cells done, in [0, 1].
using ProgressCallback = std::function<void(double fraction_done)>;

// RGB light field (3 planar channels; luminance Y in cd/m^2) of `scene` over
// `patch` on grid `shape`: for each sub-sample, the point P(u, v) on the patch
// and the direction d = DirectionAt(patch, kappa, lambda) leaving it; L(P, d)
// is the radiance found by tracing from P into the luminaire along -d. Throws
// nfp::Error on invalid options, patch or shape.
LightField TrueLightField(const Scene& scene, const Patch& patch, const GridShape& shape,
                          const TruthOptions& options, const ProgressCallback& progress = {},
                          TruthSummary* summary = nullptr);

}  // namespace nfp::acquisition
