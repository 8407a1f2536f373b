// Errors and invariants shared by every nearfield module.
//
// nfp::Error is the one exception type for bad input: a file, a configuration,
// a command-line value. It carries where the problem is (file, line, column,
// section, field, value) and the rule that was broken, so the CLI can print a
// single clear message. Broken internal invariants are not Errors: they are
// NFP_CHECK failures, which print both values and abort.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace nfp {

struct ErrorInfo {
  std::string file;     // path of the offending file, if any
  int line = 0;         // 1-based; 0 when not known
  int column = 0;       // 1-based; 0 when not known
  std::string section;  // binary section or configuration block, e.g. "TOPO"
  std::string field;    // the field or option, e.g. "grid.nu" or "--rms"
  std::string value;    // the offending value as text
  std::string rule;     // what was wrong, in words
};

class Error : public std::runtime_error {
 public:
  explicit Error(ErrorInfo info);
  const ErrorInfo& info() const { return info_; }

 private:
  ErrorInfo info_;
};

// Formats `info` as "file:line:column: section S: field F = V: rule".
std::string FormatErrorInfo(const ErrorInfo& info);

namespace internal {
[[noreturn]] void CheckFailed(const char* file, int line, const std::string& message);

template <typename A, typename B>
std::string CheckMessage(const char* expression, const A& a, const B& b) {
  std::ostringstream out;
  out << expression << " (" << a << " vs " << b << ")";
  return out.str();
}
}  // namespace internal

}  // namespace nfp

// Invariants: always on, in every build type.
#define NFP_CHECK(condition)                                                  \
  do {                                                                        \
    if (!(condition)) ::nfp::internal::CheckFailed(__FILE__, __LINE__, #condition); \
  } while (0)

#define NFP_CHECK_OP(a, op, b)                                                    \
  do {                                                                            \
    const auto& nfp_check_a = (a);                                                \
    const auto& nfp_check_b = (b);                                                \
    if (!(nfp_check_a op nfp_check_b))                                            \
      ::nfp::internal::CheckFailed(                                               \
          __FILE__, __LINE__,                                                     \
          ::nfp::internal::CheckMessage(#a " " #op " " #b, nfp_check_a, nfp_check_b)); \
  } while (0)

#define NFP_CHECK_EQ(a, b) NFP_CHECK_OP(a, ==, b)
#define NFP_CHECK_LE(a, b) NFP_CHECK_OP(a, <=, b)
#define NFP_CHECK_LT(a, b) NFP_CHECK_OP(a, <, b)
#define NFP_CHECK_GE(a, b) NFP_CHECK_OP(a, >=, b)
