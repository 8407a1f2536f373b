// Resampling: calibrated camera pixels onto the light-field grid
// L(u, v, kappa, lambda) of a reference patch (shared/DESIGN.md), with the
// per-cell uncertainty and a coverage mask, ready for the codec.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::resample {

enum class Method {
  kNearestCamera,           // the camera whose direction is closest; a fast baseline
  kDirectionInterpolation,  // barycentric between cameras in Nusselt space, bilinear in each image
  kSplat,                   // every pixel ray splatted into the grid, then pull-push hole filling
};
std::string MethodName(Method m);  // "nearest", "interpolate", "splat"
Method ParseMethod(const std::string& name);  // throws nfp::Error naming the choices

struct ResampleOptions {
  Method method = Method::kDirectionInterpolation;
  GridShape grid{{32, 32, 32, 32}};
  int subsamples_per_axis = 2;     // stratified sub-samples per cell and axis (a speed/accuracy knob)
  int calibration_draws = 0;       // > 0: also the calibration's share of the uncertainty, by this many re-resamplings
  uint64_t seed = 1;
  int threads = 0;                 // 0: all cores
  void Validate() const;           // throws nfp::Error naming the field
};

struct ResampleSummary {
  double seconds = 0;
  double read_seconds = 0;         // of which reading and converting images
  int64_t cells = 0;
  int64_t covered_cells = 0;       // inside the direction disk and seen by some camera
  int64_t uncovered_cells = 0;     // inside the disk, seen by none (flagged, left zero)
  int positions_used = 0;
};

struct ResampledLightField {
  LightField radiance;             // channels as the capture's frames: Y, or R G B
  LightField noise_variance;       // per cell and channel: from image noise
  LightField calibration_variance; // per cell and channel: from calibration draws (zero if none)
  std::vector<uint8_t> coverage;   // per cell (grid order): 1 covered, 0 not (outside the disk or unseen)
  ResampleSummary summary;
};

// (stage, done, total).
using ResampleProgress = std::function<void(const std::string& stage, int64_t done, int64_t total)>;

// Resamples `capture`'s luminance frames onto `patch` with `calibration` (one
// pose per manifest position; unused positions are skipped). Memory is bounded
// by the grid and a few images. Throws nfp::Error for bad options, missing or
// unreadable frames, NaN / Inf pixels or wrong image sizes, naming the file.
ResampledLightField Resample(const acquisition::CaptureManifest& capture, const calibration::Calibration& calibration,
                             const Patch& patch, const ResampleOptions& options,
                             const ResampleProgress& progress = {});

}  // namespace nfp::resample
