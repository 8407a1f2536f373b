// One way for the photometry library to throw nfp::Error naming file, field,
// value and rule (internal).
#pragma once

#include <string>

#include "nfp/core/error.h"

namespace nfp::photometry::internal {

[[noreturn]] inline void Fail(const std::string& file, const std::string& field, const std::string& value,
                              const std::string& rule) {
  throw Error({.file = file, .field = field, .value = value, .rule = rule});
}

// The same for a binary file: `section` says where (a clause and a byte offset).
[[noreturn]] inline void FailAt(const std::string& file, const std::string& section, const std::string& field,
                                const std::string& value, const std::string& rule) {
  throw Error({.file = file, .section = section, .field = field, .value = value, .rule = rule});
}

}  // namespace nfp::photometry::internal
