// The viewer page's files (viewer/web/), compiled into the binary by
// viewer/embed_assets.cmake so that the server reads nothing from disk but
// the .wlf files it was given.
#pragma once

#include <span>
#include <string_view>

namespace nfp::viewer {

struct WebAsset {
  std::string_view path;          // URL path, "/" for the page
  std::string_view content_type;  // with charset for text
  std::string_view body;
};
std::span<const WebAsset> WebAssets();

}  // namespace nfp::viewer
