// Photometric answers straight from the coefficients, without a full decode.
//
// With the Nusselt map (docs/design.md), the flux leaving a patch is
// Phi = 4 W H * mean(L) over the unit 4-cube, and mean(L) is the root's smooth
// coefficient / sqrt(N). The far-field intensity is
// I(d) = W H cos(theta) * integral of L(u, v, d) du dv, built from the
// (u, v)-smooth coefficients alone (selectors with no wavelet along u or v).
#pragma once

#include <array>

#include "nfp/codec/codec.h"
#include "nfp/codec/slice.h"

namespace nfp::codec {

struct Flux {
  // Per input channel: 4 W H mean(L). For L in cd/m^2 this is in lm.
  std::array<double, kMaxChannels> per_channel = {0, 0, 0, 0};
  // Luminous flux in lm: from Y = 0.2126 R + 0.7152 G + 0.0722 B for 3
  // channels, the channel itself for 1 channel, NaN otherwise.
  double luminous_lm = 0.0;
};

// From the root alone: O(1).
Flux TotalFlux(const CompressedLightField& field);

// The mean over (u, v) of L for every direction cell: an Nk x Nl image
// (x = kappa, y = lambda), input colours. Visits only (u, v)-smooth slots.
Image SpatialMean(const CompressedLightField& field);

// Far-field intensity per direction cell, W H cos(theta_centre) * mean over
// (u, v), in cd for L in cd/m^2; 0 where the cell centre lies outside the
// direction disk. x = kappa, y = lambda.
Image FarFieldIntensity(const CompressedLightField& field);

}  // namespace nfp::codec
