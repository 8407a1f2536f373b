// Bytes as text for HTML: report.html's pictures (data: URIs) and the
// standalone viewer page's module and files (viewer/standalone.h).
#pragma once

#include <string>
#include <string_view>

namespace nfp {

// RFC 4648 base64, the standard alphabet, padded with '='.
std::string Base64(std::string_view bytes);

}  // namespace nfp
