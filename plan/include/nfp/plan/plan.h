// Adaptive positions: from a first, sparse capture, where the light field's
// angular detail is under-sampled, and the gantry positions that would sample
// it (docs/plan.md). `nfp plan` writes them as a positions.yaml that a real
// rig's controller or `nfp simulate --positions` visits.
//
// The planner resamples the first pass (depth-aware by default) on a coarse
// grid and measures, per direction cell, the angular detail the cameras'
// interpolation must bridge: the squared difference between the cell and the
// mean of its four direction neighbours, summed over the spatial cells
// (a discrete Laplacian's energy, averaged over the cell's 3x3 neighbourhood).
// Linear interpolation between cameras h apart errs by about h^2 times the
// second derivative, so the squared error a direction contributes scales as
// detail * h^4, h the distance to the nearest camera seen from the patch
// centre, measured as the cells are: in the Nusselt disk's (mu_x, mu_y).
// Candidates are an equal-area set of gantry positions on the capture's
// hemisphere, no more grazing than its most grazing camera; the plan adds,
// one at a time, the candidate with the largest detail * h^4, then updates h,
// and stops early when no candidate scores above zero (a light field with no
// angular detail needs no more positions). Kept positions are the capture's
// own. docs/plan.md measures plans against uniform layouts.
#pragma once

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/positions_yaml.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"
#include "nfp/resample/resample.h"

namespace nfp::plan {

struct PlanOptions {
  int add = 0;                    // positions to add (>= 1)
  int candidates = 0;             // candidate positions (0: 16 per position in the capture, at least 512)
  GridShape grid{{16, 16, 16, 16}};  // the first pass's resampling grid
  resample::Method method = resample::Method::kDepthInterpolation;
  // false: every direction alike, the plan fills the largest gaps (the
  // baseline the detail-weighted plan is measured against).
  bool weigh_by_detail = true;
  // true: candidates beyond the first pass's most grazing camera too.
  bool extend_reach = false;
  int threads = 0;
  void Validate() const;          // throws nfp::Error naming the field
};

struct PlanSummary {
  int kept = 0, added = 0, candidates = 0;
  double seconds = 0;
  // The planner's own measure (sum over direction cells of detail * h^4,
  // relative to the first pass's): what it predicts is left of the
  // interpolation's squared error, not a measured error.
  double predicted_remaining = 1.0;
};

// The capture's used positions (nominal angles, in order) followed by
// `options.add` planned ones. Throws nfp::Error for bad options or a
// calibration with fewer than three used positions.
acquisition::PositionList PlanPositions(const acquisition::CaptureManifest& capture,
                                        const calibration::Calibration& calibration, const Patch& patch,
                                        const PlanOptions& options, PlanSummary* summary = nullptr);

}  // namespace nfp::plan
