// Analytic light fields for demos, tests and benchmarks.
//
// These stand in for measured data where a closed form is wanted: the
// baffled lamp has the sharp edges and the zero region outside the direction
// disk that real luminaires have; the Lambertian panel has a known flux;
// the random field is incompressible. Real scenes come from acquisition/.
// Library nfp::synthetic (tests, benchmarks, fuzz seeds), not nfp::core.
#pragma once

#include <cstdint>

#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp {

struct BaffledLampOptions {
  double luminance_cd_m2 = 5000.0;  // diffuser luminance seen between the blades
  int blades = 8;                   // louver blades across u
  double blade_depth = 0.12;        // blade depth over blade spacing... in patch-width units
  double blade_luminance_ratio = 0.3;  // specular blades show a dimmer, cooler image
  int subsamples_per_axis = 2;      // stratified sub-samples per cell and axis (cell averages)
};

// A ceiling lamp behind parallel louver blades, RGB (or its luminance when
// `channels` is 1), seen through a 0.6 m x 0.3 m patch. Zero outside the disk.
LightField BaffledLampLightField(const GridShape& shape, int channels,
                                 const BaffledLampOptions& options = {});
Patch BaffledLampPatch();

// A uniform Lambertian emitter: L = luminance inside the direction disk (cell
// averages weighted by the disk coverage), zero outside. Flux = pi L W H.
LightField LambertianPanelLightField(const GridShape& shape, int channels, double luminance_cd_m2);

// Independent uniform samples in [lo, hi), seeded.
LightField RandomLightField(const GridShape& shape, int channels, uint64_t seed, float lo = 0.0f,
                            float hi = 1.0f);

}  // namespace nfp
