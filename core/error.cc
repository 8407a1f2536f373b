#include "nfp/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace nfp {

std::string FormatErrorInfo(const ErrorInfo& info) {
  std::string out;
  if (!info.file.empty()) {
    out += info.file;
    if (info.line > 0) {
      out += ":" + std::to_string(info.line);
      if (info.column > 0) out += ":" + std::to_string(info.column);
    }
    out += ": ";
  }
  if (!info.section.empty()) out += "section " + info.section + ": ";
  if (!info.field.empty()) {
    out += info.field;
    if (!info.value.empty()) out += " = " + info.value;
    out += ": ";
  }
  out += info.rule.empty() ? std::string("invalid input") : info.rule;
  return out;
}

Error::Error(ErrorInfo info) : std::runtime_error(FormatErrorInfo(info)), info_(std::move(info)) {}

namespace internal {
void CheckFailed(const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "%s:%d: check failed: %s\n", file, line, message.c_str());
  std::abort();
}
}  // namespace internal

}  // namespace nfp
