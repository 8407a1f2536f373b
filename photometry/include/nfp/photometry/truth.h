// The simulator's photometric truth, computed from the scene itself by the
// tracer, for checking what the exports compute from a .wlf.
//
// Far-field intensity: I(d) = sum over patches of the integral over the
// patch of L(P, d) (d . N) dA, with L(P, d) the radiance found by tracing
// from P into the luminaire along -d (as the true light field does,
// acquisition/light_field.h). Illuminance at a receiver point X with unit
// normal n: E(X) = sum over patches of the integral of
// L(P, d) (d . N) (-d . n) / r^2 dA, d = (X - P) / r, r = |X - P|, taken
// where both cosines are positive. Both integrals use n x n jittered strata
// on each patch (a fixed seed per query, so results do not depend on the
// thread count) and luminance Y from the tracer's RGB.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "nfp/acquisition/scene.h"
#include "nfp/acquisition/tracer.h"

namespace nfp::photometry {

struct TruthSampling {
  int strata_per_axis = 32;  // n: n^2 points per patch and query, 1 to 4096
  int paths_per_point = 1;   // traced paths at each point (the reflector is path traced), 1 to 65536
  uint64_t seed = 1;
  int threads = 0;  // 0: hardware concurrency
  acquisition::TracerOptions tracer;
  void Validate() const;  // throws nfp::Error naming the field
};

// cd, one per direction (unit vectors of the luminaire frame).
std::vector<double> TrueIntensity(const acquisition::Scene& scene, std::span<const Patch> patches,
                                  std::span<const Eigen::Vector3d> directions, const TruthSampling& sampling);

// lm leaving through the patches: 4 W H times the mean of L over
// (u, v, mu_x, mu_y) in [0, 1]^2 x [-1, 1]^2 (0 outside the disk), from n^2
// jittered strata of (u, v) each paired with a jittered stratum of
// (mu_x, mu_y) (a Latin pairing of the two n^2 grids).
double TrueFlux(const acquisition::Scene& scene, std::span<const Patch> patches, const TruthSampling& sampling);

// lx, one per receiver point; `normals` unit, one per point.
std::vector<double> TrueIlluminance(const acquisition::Scene& scene, std::span<const Patch> patches,
                                    std::span<const Eigen::Vector3d> points, std::span<const Eigen::Vector3d> normals,
                                    const TruthSampling& sampling);

// sqrt(sum (a - reference)^2 / sum reference^2) over the pairs (0 if the
// reference is all zero): how the commands compare a table with the truth.
double RelativeRms(std::span<const double> a, std::span<const double> reference);

}  // namespace nfp::photometry
