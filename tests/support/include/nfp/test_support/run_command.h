// Running a built binary from a test: its exit status and what it printed,
// as the command-line tests check them.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace nfp::test_support {

struct CommandResult {
  int status;          // exit status; -1 if it did not exit normally
  std::string output;  // stdout and stderr together, or stdout alone when stderr goes to a file
};

// Runs `binary args` through the shell; its stderr goes to `stderr_file`
// when one is given, else into the output with stdout.
inline CommandResult RunCommand(const std::string& binary, const std::string& args,
                                const std::string& stderr_file = "") {
  const std::string command = binary + " " + args + (stderr_file.empty() ? " 2>&1" : " 2>" + stderr_file);
  FILE* pipe = popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr) << command;
  if (pipe == nullptr) return {-1, ""};
  std::string output;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

}  // namespace nfp::test_support
