#include "nfp/io/exr_atlas.h"

#include <OpenImageIO/imageio.h>

#include <charconv>
#include <string_view>

#include "nfp/core/error.h"
#include "oiio_write.h"

namespace nfp::io {
namespace {

[[noreturn]] void Fail(const std::string& file, const std::string& field, const std::string& rule,
                       const std::string& value = "") {
  throw Error({.file = file, .field = field, .value = value, .rule = rule});
}

// Parses "Nu Nv Nk Nl": four decimal integers separated by whitespace, nothing else.
GridShape ParseGridAttribute(const std::string& text, const std::string& file) {
  GridShape grid;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  auto skip_space = [&] {
    while (p != end && (*p == ' ' || *p == '\t')) ++p;
  };
  const std::string rule = "must be four integers \"Nu Nv Nk Nl\"";
  for (int a = 0; a < kNumAxes; ++a) {
    skip_space();
    const auto [next, ec] = std::from_chars(p, end, grid.size[a]);
    if (ec != std::errc() || (next != end && *next != ' ' && *next != '\t')) {
      Fail(file, kExrGridAttribute, rule, "\"" + text + "\"");
    }
    p = next;
  }
  skip_space();
  if (p != end) Fail(file, kExrGridAttribute, rule, "\"" + text + "\"");
  try {
    ValidateGridShape(grid, kExrGridAttribute);
  } catch (const Error& e) {
    ErrorInfo info = e.info();
    info.file = file;
    throw Error(std::move(info));
  }
  return grid;
}

}  // namespace

std::vector<std::string> AtlasChannelNames(int channels) {
  switch (channels) {
    case 1: return {"Y"};
    case 2: return {"c0", "c1"};
    case 3: return {"R", "G", "B"};
    case 4: return {"R", "G", "B", "A"};
    default:
      throw Error({.field = "channels", .value = std::to_string(channels),
                   .rule = "must be in [1, " + std::to_string(kMaxChannels) + "]"});
  }
}

void WriteLightFieldExr(const std::filesystem::path& path, const LightField& field) {
  const GridShape& g = field.shape();
  const int channels = field.channels();
  const int width = g.nk() * g.nu();
  const int height = g.nl() * g.nv();
  std::vector<float> pixels(static_cast<size_t>(field.data().size()));
  for (int c = 0; c < channels; ++c) {
    for (int l = 0; l < g.nl(); ++l) {
      for (int v = 0; v < g.nv(); ++v) {
        const int64_t y = int64_t{l} * g.nv() + v;
        for (int k = 0; k < g.nk(); ++k) {
          for (int u = 0; u < g.nu(); ++u) {
            const int64_t x = int64_t{k} * g.nu() + u;
            pixels[(y * width + x) * channels + c] = field.at(u, v, k, l, c);
          }
        }
      }
    }
  }
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = AtlasChannelNames(channels);
  spec.alpha_channel = channels == 4 ? 3 : -1;
  spec.attribute("compression", "zip");
  spec.attribute(kExrGridAttribute, std::to_string(g.nu()) + " " + std::to_string(g.nv()) + " " +
                                        std::to_string(g.nk()) + " " + std::to_string(g.nl()));
  internal::WriteImageAtomic(path, spec, OIIO::TypeDesc::FLOAT, pixels.data());
}

LightField ReadLightFieldExr(const std::filesystem::path& path) {
  const std::string file = path.string();
  auto in = OIIO::ImageInput::open(file);
  if (!in) Fail(file, "", "OpenImageIO cannot open it: " + OIIO::geterror());
  if (std::string_view(in->format_name()) != "openexr") {
    Fail(file, "", "not an OpenEXR file", in->format_name());
  }
  const OIIO::ImageSpec& spec = in->spec();
  const std::string attribute = spec.get_string_attribute(kExrGridAttribute);
  if (attribute.empty()) {
    Fail(file, kExrGridAttribute,
         "missing: the attribute \"Nu Nv Nk Nl\" that gives the atlas block layout");
  }
  const GridShape grid = ParseGridAttribute(attribute, file);
  const int64_t width = int64_t{grid.nk()} * grid.nu();
  const int64_t height = int64_t{grid.nl()} * grid.nv();
  if (spec.width != width || spec.height != height || spec.depth != 1) {
    Fail(file, kExrGridAttribute,
         "inconsistent with the image size: expected " + std::to_string(width) + " x " +
             std::to_string(height) + " (Nk*Nu x Nl*Nv), the image is " +
             std::to_string(spec.width) + " x " + std::to_string(spec.height) +
             (spec.depth != 1 ? " x " + std::to_string(spec.depth) : ""),
         "\"" + attribute + "\"");
  }
  if (spec.x != 0 || spec.y != 0 || spec.z != 0) {
    Fail(file, "dataWindow", "the data window must start at (0, 0)",
         std::to_string(spec.x) + ", " + std::to_string(spec.y));
  }
  const int channels = spec.nchannels;
  if (channels < 1 || channels > kMaxChannels) {
    Fail(file, "channels", "must be in [1, " + std::to_string(kMaxChannels) + "]",
         std::to_string(channels));
  }
  // OpenEXR stores channels sorted by name; find each one by its name.
  const std::vector<std::string> names = AtlasChannelNames(channels);
  std::vector<int> source(channels);
  for (int c = 0; c < channels; ++c) {
    int found = -1;
    for (int s = 0; s < channels; ++s) {
      if (spec.channel_name(s) == names[c]) found = s;
    }
    if (found < 0) {
      std::string have;
      for (int s = 0; s < channels; ++s) have += (s ? "," : "") + std::string(spec.channel_name(s));
      Fail(file, "channels", "a " + std::to_string(channels) + "-channel atlas needs channel \"" +
                                 names[c] + "\"", have);
    }
    source[c] = found;
  }

  LightField field(grid, channels);  // the grid is validated, so this size is bounded
  std::vector<float> pixels(field.data().size());
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data())) {
    Fail(file, "", "OpenImageIO read_image failed: " + in->geterror());
  }
  if (!in->close()) Fail(file, "", "OpenImageIO close failed: " + in->geterror());

  for (int c = 0; c < channels; ++c) {
    for (int l = 0; l < grid.nl(); ++l) {
      for (int v = 0; v < grid.nv(); ++v) {
        const int64_t y = int64_t{l} * grid.nv() + v;
        for (int k = 0; k < grid.nk(); ++k) {
          for (int u = 0; u < grid.nu(); ++u) {
            const int64_t x = int64_t{k} * grid.nu() + u;
            field.at(u, v, k, l, c) = pixels[(y * width + x) * channels + source[c]];
          }
        }
      }
    }
  }
  field.CheckFinite(file);
  return field;
}

}  // namespace nfp::io
