// Light fields as OpenEXR atlases of sub-aperture images, for looking at a
// field in an image viewer and for exchange with tools that read EXR.
//
// One image of width Nk*Nu and height Nl*Nv holds every sub-aperture image:
// the Nu x Nv block whose origin is x = k*Nu, y = l*Nv is the image for the
// direction cell (kappa = k, lambda = l), and within it x = u, y = v. So pixel
// (x, y) holds L(u = x % Nu, v = y % Nv, kappa = x / Nu, lambda = y / Nv).
// Channels are named "Y" (1), "c0", "c1" (2), "R", "G", "B" (3) or
// "R", "G", "B", "A" (4); pixels are float32 with ZIP compression. The string
// attribute "nfp:grid" = "Nu Nv Nk Nl" records the block layout. See
// docs/formats.md.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "nfp/core/grid.h"

namespace nfp::io {

// Name of the EXR header attribute that holds "Nu Nv Nk Nl".
inline constexpr const char* kExrGridAttribute = "nfp:grid";

// The channel names used for `channels` in [1, kMaxChannels] (see above).
std::vector<std::string> AtlasChannelNames(int channels);

// Writes `field` as an atlas, atomically: OpenImageIO writes a temporary file
// beside `path` that is then renamed over it. Throws nfp::Error naming the
// file and carrying OpenImageIO's error text if anything fails; no temporary
// is left behind.
void WriteLightFieldExr(const std::filesystem::path& path, const LightField& field);

// Reads an atlas written as above (float32 or half pixels, converted to
// float). Throws nfp::Error naming the file if it is not OpenEXR, if
// "nfp:grid" is missing, malformed, not a valid grid or inconsistent with the
// image size, if the channels are not those listed above, if OpenImageIO
// fails (its error text is included), or if a sample is NaN or Inf.
LightField ReadLightFieldExr(const std::filesystem::path& path);

}  // namespace nfp::io
