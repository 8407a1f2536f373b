// Internal: atomic image writes through OpenImageIO, shared by the atlas and
// plain-image writers.
#pragma once

#include <OpenImageIO/imageio.h>

#include <filesystem>

namespace nfp::io::internal {

// Writes one image with OpenImageIO to a temporary file beside `path` (with
// the same extension, so OpenImageIO picks the same format), fsyncs it and
// renames it over `path`. `pixels` are interleaved, of type `format`. Throws
// nfp::Error naming `path`, with OpenImageIO's error text; on failure the
// temporary is removed and `path` is left as it was.
void WriteImageAtomic(const std::filesystem::path& path, const OIIO::ImageSpec& spec,
                      OIIO::TypeDesc format, const void* pixels);

}  // namespace nfp::io::internal
