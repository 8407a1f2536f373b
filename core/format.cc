#include "nfp/core/format.h"

#include <cstdio>

namespace nfp {

std::string Fixed(double x, int digits) {
  // Sized first: 1e300 with two decimals is 304 characters.
  const int n = std::snprintf(nullptr, 0, "%.*f", digits, x);
  std::string text(static_cast<size_t>(n > 0 ? n : 0), '\0');
  std::snprintf(text.data(), text.size() + 1, "%.*f", digits, x);
  return text;
}

std::string Percent(double fraction) { return Fixed(100 * fraction, 2) + " %"; }

}  // namespace nfp
