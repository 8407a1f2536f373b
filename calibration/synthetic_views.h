// Synthetic board observations for the solver's tests and benchmark: a rig's
// true camera and poses (acquisition::RealiseRig), board corners projected
// through them, seeded Gaussian noise of known sigma, and what a detector
// would leave out (corners outside the image or where the lens squeezes the
// image more than 4:1, boards more edge-on than 75 degrees). No rendering.
#pragma once

#include <cstdint>
#include <vector>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/rig.h"
#include "nfp/calibration/observations.h"

namespace nfp::calibration::internal {

struct Synthetic {
  acquisition::RigSpec rig;
  acquisition::RigRealisation real;
  acquisition::CaptureManifest capture;
  std::vector<ViewObservations> views;
};

// The manifest a capture of `rig` would have (no files).
acquisition::CaptureManifest ManifestOf(const acquisition::RigSpec& rig, const acquisition::RigRealisation& real);

// Board corners through `camera` from `camera_from_board`, plus N(0, sigma_px)
// noise per coordinate, drawn from `rng`.
ViewObservations Observe(const acquisition::CameraIntrinsics& camera, const acquisition::CalibrationBoard& board,
                         const acquisition::Pose& camera_from_board, double sigma_px, acquisition::PortableNormal& rng);

// The rig's intrinsics views and positions (at most `max_positions`, evenly
// spread over the rig's order; 0: all), noise `sigma_px` from `seed`.
Synthetic MakeSynthetic(const acquisition::RigSpec& rig, double sigma_px, uint64_t seed, int max_positions = 0);

}  // namespace nfp::calibration::internal
