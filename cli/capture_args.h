// Arguments several commands share: a --grid and a --calibration choice.
#pragma once

#include <string>
#include <utility>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/grid.h"

namespace nfp::cli {

// "N" or "Nu,Nv,Nk,Nl" (powers of two); throws nfp::Error naming --grid.
GridShape ParseGrid(const std::string& text);

// "K/N" with 0 <= K < N into (K, N) (--shard of simulate and resample);
// throws nfp::Error naming --shard.
std::pair<int, int> ParseShard(const std::string& text);

// "truth": the simulator's true camera and poses (evaluation only: a real
// capture has no truth/); "nominal": the manifest's datasheet camera on the
// nominal gantry (the uncalibrated baseline); otherwise a calibration.yaml.
calibration::Calibration LoadCalibration(const std::string& which, const acquisition::CaptureManifest& m);

}  // namespace nfp::cli
