// Writing plain images (slices, renders) for people to look at.
//
// The CLI's slice and render commands produce row-major images; this writes
// them as OpenEXR (float32, exact) or 16-bit PNG (quantised), chosen by the
// file extension.
#pragma once

#include <filesystem>

namespace nfp::io {

// Writes a `width` x `height` image with `channels` (1 to 4) interleaved
// floats per pixel, rows top to bottom, to `path`, atomically.
//   .exr: float32, ZIP compression, values as they are; `normalise` is
//         ignored. Channel names as for the light-field atlas (exr_atlas.h).
//   .png: 16-bit, no transfer function applied (values are written linearly).
//         With `normalise`, every value is divided by the largest one (if it
//         is positive) so the maximum maps to 65535; values are then clamped
//         to [0, 1] and rounded to the nearest of the 65536 levels. 1, 2, 3
//         and 4 channels are grey, grey + alpha, RGB and RGBA; alpha is
//         written unassociated, as given.
// The extension is matched without regard to case. Throws nfp::Error for
// another extension, sizes out of range, a NaN or Inf in PNG output (naming
// the pixel), or a failed write (with OpenImageIO's error text).
void WriteImage(const std::filesystem::path& path, const float* data, int width, int height,
                int channels, bool normalise);

}  // namespace nfp::io
