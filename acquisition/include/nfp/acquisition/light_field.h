// The true light field of a scene over one reference patch, with its noise.
//
// Each cell (u, v, kappa, lambda) of the grid holds the average of the
// radiance L leaving the patch over the cell (the box filter of docs/design.md).
// Sub-samples outside the direction disk count as zero, so cells cut by the
// rim average over their inside part. This is the ground truth that captures
// are measured against; it is deterministic for a seed whatever the thread
// count.
//
// Sampling (issue 11): each cell is two independent estimates A and B, each
// a prefix of an Owen-scrambled 4D Sobol sequence (sobol.h) with its own
// scramble. The truth is their mean; the variance of that mean is estimated
// per cell and channel as (A - B)^2 / 4, which is unbiased for any
// randomised sampling (the two scrambles are independent and each estimate
// is unbiased), quasi-random included, where the samples' own variance would
// overstate it. Samples are spent where the cell needs them:
//   1. every cell gets `first_samples` (half to A, half to B); a cell whose
//      first samples all return the same radiance (wholly black, wholly one
//      tube) is done;
//   2. the rest get n_i samples in proportion to their samples' standard
//      deviation sigma_i (Neyman allocation, which minimises the total
//      sigma_i^2 / n_i for the samples spent), with the constant chosen so
//      that the Monte Carlo variance sum sigma_i^2 / n_i meets
//      `target_relative_noise` (relative to the field's RMS, over all cells
//      and channels, on this grid); n_i is rounded up to a power of two (a
//      Sobol prefix of 2^m points is a net) and capped at `max_samples`.
// Scrambled Sobol points do better than Monte Carlo on these piecewise
// smooth cells, so the measured noise ends up below the target.
#pragma once

#include <cstdint>
#include <functional>

#include "nfp/acquisition/scene.h"
#include "nfp/acquisition/tracer.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::acquisition {

struct TruthOptions {
  int first_samples = 16;             // per cell, A and B together: a power of two in [2, 65536]
  // The cap binds on the lamp (its diffuse reflector is path traced, so
  // nearly every cell is noisy): 128 keeps `nfp demo`'s truth near a minute
  // on 2 cores (docs/truth.md measures it).
  int max_samples = 128;              // per cell: a power of two in [first_samples, 65536]
  double target_relative_noise = 0.02;  // RMS noise / RMS of the field on this grid; 0: first samples only
  uint64_t seed = 1;
  int threads = 0;  // 0: std::thread::hardware_concurrency()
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
  // The estimated noise of the truth: sqrt(mean noise variance) / RMS of the
  // field, over all cells and channels of this grid.
  double noise_relative_rms = 0.0;
  double field_rms = 0.0;      // RMS of the field over all cells and channels
  int64_t cells_refined = 0;   // cells given more than the first samples
  int64_t cells_at_max = 0;    // of which capped at max_samples
};

// The truth and its noise: per cell and channel, the estimated variance of
// the cell's value (the mean of A and B).
struct TruthField {
  LightField radiance;
  LightField noise_variance;
};

// Called from one thread at a time with the fraction of the work done, in [0, 1].
using ProgressCallback = std::function<void(double fraction_done)>;

// RGB light field (3 planar channels; luminance Y in cd/m^2) of `scene` over
// `patch` on grid `shape`, with its noise: for each sub-sample, the point
// P(u, v) on the patch and the direction d = DirectionAt(patch, kappa,
// lambda) leaving it; L(P, d) is the radiance found by tracing from P into
// the luminaire along -d. Throws nfp::Error on invalid options, patch or
// shape.
TruthField TrueLightFieldWithNoise(const Scene& scene, const Patch& patch, const GridShape& shape,
                                   const TruthOptions& options, const ProgressCallback& progress = {},
                                   TruthSummary* summary = nullptr);

// The radiance alone.
LightField TrueLightField(const Scene& scene, const Patch& patch, const GridShape& shape,
                          const TruthOptions& options, const ProgressCallback& progress = {},
                          TruthSummary* summary = nullptr);

}  // namespace nfp::acquisition
