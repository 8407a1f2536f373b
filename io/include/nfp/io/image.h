// Writing plain images (slices, renders) for people to look at.
//
// The CLI's slice and render commands produce row-major images; this writes
// them as OpenEXR (float32, exact) or 16-bit PNG (quantised), chosen by the
// file extension.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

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

// Camera frames as a rig stores them: 16-bit PNG samples written as given
// (`channels` interleaved per pixel, rows top to bottom), atomically.
void WritePng16(const std::filesystem::path& path, const uint16_t* samples, int width, int height,
                int channels);

struct Png16 {
  int width = 0, height = 0, channels = 0;
  std::vector<uint16_t> samples;  // interleaved
};
// Reads a PNG as 16-bit samples (8-bit files are widened by OpenImageIO's
// rule, x * 257). Throws nfp::Error naming the file for anything unreadable.
Png16 ReadPng16(const std::filesystem::path& path);

// Any image OpenImageIO reads (PNG, TIFF, JPEG, OpenEXR ...), with how its
// samples are stored: 8- or 16-bit integers (in `integers`, as stored, not
// rescaled), or floating point (half or float, in `floats`). Interleaved,
// rows top to bottom. Throws nfp::Error naming the file for anything
// unreadable, another sample type, or sizes beyond 65536 px or 4 channels.
struct StoredImage {
  enum class Type { kUint8, kUint16, kFloat };
  int width = 0, height = 0, channels = 0;
  Type type = Type::kUint8;
  std::vector<uint16_t> integers;  // kUint8, kUint16
  std::vector<float> floats;       // kFloat
};
StoredImage ReadStoredImage(const std::filesystem::path& path);

}  // namespace nfp::io
