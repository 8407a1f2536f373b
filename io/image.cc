#include "nfp/io/image.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/core/grid.h"
#include "nfp/io/exr_atlas.h"
#include "oiio_write.h"

namespace nfp::io {
namespace {

// The largest 16-bit PNG level.
constexpr double kPngMaxLevel = 65535.0;

std::string LowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

void WriteImage(const std::filesystem::path& path, const float* data, int width, int height,
                int channels, bool normalise) {
  const std::string file = path.string();
  if (width < 1 || height < 1) {
    throw Error({.file = file, .field = "size",
                 .value = std::to_string(width) + " x " + std::to_string(height),
                 .rule = "width and height must be at least 1"});
  }
  if (channels < 1 || channels > kMaxChannels) {
    throw Error({.file = file, .field = "channels", .value = std::to_string(channels),
                 .rule = "must be in [1, " + std::to_string(kMaxChannels) + "]"});
  }
  NFP_CHECK(data != nullptr);
  const std::string ext = LowerExtension(path);
  const size_t count = static_cast<size_t>(width) * static_cast<size_t>(height) * channels;
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = AtlasChannelNames(channels);
  spec.alpha_channel = channels == 4 ? 3 : -1;

  if (ext == ".exr") {
    spec.attribute("compression", "zip");
    internal::WriteImageAtomic(path, spec, OIIO::TypeDesc::FLOAT, data);
    return;
  }
  if (ext != ".png") {
    throw Error({.file = file, .field = "extension", .value = ext.empty() ? "(none)" : ext,
                 .rule = "unknown image type; use .exr or .png"});
  }

  for (size_t i = 0; i < count; ++i) {
    if (!std::isfinite(data[i])) {
      const size_t pixel = i / channels;
      throw Error({.file = file,
                   .field = "pixel (x=" + std::to_string(pixel % width) +
                            ", y=" + std::to_string(pixel / width) +
                            ", channel=" + std::to_string(i % channels) + ")",
                   .value = std::isnan(data[i]) ? "NaN" : "Inf",
                   .rule = "PNG output needs finite values"});
    }
  }
  double scale = 1.0;
  if (normalise) {
    const float max = *std::max_element(data, data + count);
    if (max > 0.0f) scale = 1.0 / max;
  }
  std::vector<uint16_t> levels(count);
  for (size_t i = 0; i < count; ++i) {
    const double x = std::clamp(data[i] * scale, 0.0, 1.0);
    levels[i] = static_cast<uint16_t>(std::lround(x * kPngMaxLevel));
  }
  spec.set_format(OIIO::TypeDesc::UINT16);
  // The values are not premultiplied; stop OpenImageIO from un-associating them.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  internal::WriteImageAtomic(path, spec, OIIO::TypeDesc::UINT16, levels.data());
}

namespace {
constexpr int kPng16CompressionLevel = 1;
}  // namespace

void WritePng16(const std::filesystem::path& path, const uint16_t* samples, int width, int height,
                int channels) {
  if (width < 1 || height < 1 || width > (1 << 16) || height > (1 << 16) || channels < 1 || channels > 4) {
    throw Error({.file = path.string(), .field = "size",
                 .value = std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(channels),
                 .rule = "width and height must be in [1, 65536], channels in [1, 4]"});
  }
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT16);
  // Noisy 12-bit frames gain little from zlib's harder levels, which cost
  // most of a simulation's time at the default level 6.
  spec.attribute("png:compressionLevel", kPng16CompressionLevel);
  internal::WriteImageAtomic(path, spec, OIIO::TypeDesc::UINT16, samples);
}

namespace {

// Opens an image and checks its size before anything is allocated for it.
std::unique_ptr<OIIO::ImageInput> OpenImage(const std::string& file) {
  auto in = OIIO::ImageInput::open(file);
  if (!in) throw Error({.file = file, .rule = "cannot open image: " + OIIO::geterror()});
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width < 1 || spec.height < 1 || spec.width > (1 << 16) || spec.height > (1 << 16) ||
      spec.nchannels < 1 || spec.nchannels > 4 || spec.depth != 1) {
    throw Error({.file = file, .field = "size", .rule = "not a 2D image of 1 to 4 channels up to 65536 pixels a side"});
  }
  return in;
}

}  // namespace

Png16 ReadPng16(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::unique_ptr<OIIO::ImageInput> in = OpenImage(file);
  const OIIO::ImageSpec& spec = in->spec();
  Png16 out{spec.width, spec.height, spec.nchannels,
            std::vector<uint16_t>(static_cast<size_t>(spec.width) * spec.height * spec.nchannels)};
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT16, out.samples.data())) {
    throw Error({.file = file, .rule = "cannot read image: " + in->geterror()});
  }
  in->close();
  return out;
}

StoredImage ReadStoredImage(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::unique_ptr<OIIO::ImageInput> in = OpenImage(file);
  const OIIO::ImageSpec& spec = in->spec();
  StoredImage out;
  out.width = spec.width;
  out.height = spec.height;
  out.channels = spec.nchannels;
  const size_t n = static_cast<size_t>(spec.width) * spec.height * spec.nchannels;
  const OIIO::TypeDesc t = spec.format;
  bool ok = false;
  if (t == OIIO::TypeDesc::UINT8 || t == OIIO::TypeDesc::UINT16) {
    out.type = t == OIIO::TypeDesc::UINT8 ? StoredImage::Type::kUint8 : StoredImage::Type::kUint16;
    out.integers.resize(n);
    if (t == OIIO::TypeDesc::UINT8) {
      std::vector<uint8_t> bytes(n);
      ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, bytes.data());
      std::copy(bytes.begin(), bytes.end(), out.integers.begin());
    } else {
      ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT16, out.integers.data());
    }
  } else if (t == OIIO::TypeDesc::HALF || t == OIIO::TypeDesc::FLOAT) {
    out.type = StoredImage::Type::kFloat;
    out.floats.resize(n);
    ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.floats.data());
  } else {
    throw Error({.file = file, .value = t.c_str(), .rule = "samples must be 8- or 16-bit integers, or half or float"});
  }
  if (!ok) throw Error({.file = file, .rule = "cannot read image: " + in->geterror()});
  in->close();
  return out;
}

}  // namespace nfp::io
