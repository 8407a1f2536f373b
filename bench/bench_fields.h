// Shared inputs of the codec benchmarks: the test fields, their encodings and
// zfp at the same error, built once per size and kept for the whole run.
//
// Every comparison is made at equal measured RMS error: the tree's error is
// measured by decoding, and zfp gets the largest fixed-accuracy tolerance
// whose own measured RMS is no larger. zfp snaps tolerances to powers of two,
// so the search runs over the exponent.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <zfp/constarray4.hpp>

#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"

namespace nfp::bench {

// Relative RMS of the encodings that the speed benchmarks read: a mid-quality
// setting (visually clean on the lamp), where the tree has real depth.
inline constexpr double kSpeedRelativeRms = 0.05;
// Seed of the random query points, so every method sees the same points.
inline constexpr uint64_t kPointSeed = 20240601;
// Points per batch: large enough that per-batch overhead vanishes, small
// enough that the points themselves stay in L1/L2.
inline constexpr int kPointsPerBatch = 4096;

GridShape CubeShape(int n);  // n^4

// The baffled lamp at n^4 (1 channel: luminance; 3: RGB), generated once.
const LightField& LampField(int n, int channels);

// Result of a zfp fixed-accuracy search.
struct ZfpMatch {
  double tolerance = 0.0;  // the power of two used
  double rms = 0.0;        // measured over all samples and channels
  uint64_t bytes = 0;      // zfp_compress stream bytes, summed over channels
  // The next power of two up, whose RMS exceeds the target: with the match
  // it brackets zfp's size at exactly the target RMS.
  double rms_above = 0.0;
  uint64_t bytes_above = 0;
};

// Compresses each channel of `field` as a 4D zfp stream at `tolerance` and
// measures the RMS of the round trip.
ZfpMatch ZfpAtTolerance(const LightField& field, double tolerance);
// The largest power-of-two tolerance whose measured RMS is <= target_rms.
ZfpMatch ZfpForRms(const LightField& field, double target_rms);

// One-channel lamp encoded at kSpeedRelativeRms (auto step), with everything
// the point and slice benchmarks compare it against.
struct LumaSetup {
  const LightField* field = nullptr;
  codec::CompressedLightField compressed;
  double tree_rms = 0.0;  // measured by decoding
  ZfpMatch zfp_match;
  std::unique_ptr<zfp::const_array4<float>> zfp;  // default cache
  double zfp_array_rms = 0.0;  // measured from the array itself
  std::vector<float> points;   // kPointsPerBatch rows of (u, v, kappa, lambda) in [0, 1)
};
const LumaSetup& GetLumaSetup(int n);

}  // namespace nfp::bench
