// A file written in pieces that appears whole or not at all: the streaming
// form of nfp::WriteFileAtomic (nfp/core/file_io.h), for outputs too large
// to hold in memory (ray files).
//
// The bytes go to a temporary file in the target's directory; Commit()
// fsyncs it, renames it over the target and fsyncs the directory. A writer
// destroyed without Commit() (an exception on the way) removes its
// temporary and leaves any old target untouched.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace nfp {

class AtomicFileWriter {
 public:
  // Creates the temporary file. Throws nfp::Error naming `path` and the
  // failing system call.
  explicit AtomicFileWriter(const std::filesystem::path& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void Append(std::span<const char> bytes);
  void Append(const std::string& bytes) { Append(std::span<const char>(bytes.data(), bytes.size())); }
  uint64_t bytes_written() const { return written_; }
  void Commit();

 private:
  [[noreturn]] void Fail(const std::string& call);

  std::filesystem::path path_;
  std::string tmp_;
  int fd_ = -1;
  uint64_t written_ = 0;
};

// A directory written in pieces that appears whole or not at all (a
// capture): the files go into `.NAME.partial` beside `path` (cleared and
// created here); Commit() removes an empty `path` and renames the staging
// directory onto it. Destroyed without Commit(), the staging directory is
// removed and `path` is left as it was.
class StagingDirectory {
 public:
  // `what` names the directory in errors ("the capture").
  StagingDirectory(const std::filesystem::path& path, std::string what);
  ~StagingDirectory();
  StagingDirectory(const StagingDirectory&) = delete;
  StagingDirectory& operator=(const StagingDirectory&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  // Throws nfp::Error naming the target if the rename fails.
  void Commit();

 private:
  std::filesystem::path target_, staging_;
  std::string what_;
  bool committed_ = false;
};

}  // namespace nfp
