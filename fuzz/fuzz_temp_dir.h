// A temporary directory for harnesses whose reader takes a path: made on
// first use (mkdtemp under $TMPDIR or /tmp, one per fuzzing process) and
// removed at exit(). libFuzzer ends a -max_total_time run with _Exit, which
// skips that, so scripts/fuzz.sh points TMPDIR into its own work directory.
#pragma once

#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace nfp::fuzz {

// The directory, `prefix` followed by six random characters. Traps if it
// cannot be made (a broken harness, not a bug in the reader).
inline const std::filesystem::path& FuzzTempDir(const char* prefix) {
  static const std::filesystem::path dir = [prefix] {
    std::string pattern = (std::filesystem::temp_directory_path() / (std::string(prefix) + "XXXXXX")).string();
    if (!mkdtemp(pattern.data())) __builtin_trap();
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(FuzzTempDir(""), ignored);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

}  // namespace nfp::fuzz
