// Temporary paths for tests that cannot collide: the process id is part of
// the name, so two build trees (or two ctest runs) testing at once each get
// their own file or directory under the system's temporary directory.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace nfp::test_support {

// temp_directory_path() / "STEM_PID" (nothing is created or removed).
inline std::filesystem::path UniqueTempPath(const std::string& stem) {
  return std::filesystem::temp_directory_path() / (stem + "_" + std::to_string(::getpid()));
}

}  // namespace nfp::test_support
