#include "nfp/core/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <vector>

#include "nfp/core/atomic_file.h"
#include "nfp/core/error.h"

namespace nfp {
namespace {

[[noreturn]] void ThrowSystem(const std::filesystem::path& path, const std::string& call) {
  throw Error({.file = path.string(), .rule = call + " failed: " + std::strerror(errno)});
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(const std::filesystem::path& path) : path_(path) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::string tmpl = (dir / ("." + path.filename().string() + ".tmp.XXXXXX")).string();
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  fd_ = ::mkstemp(name.data());
  if (fd_ < 0) ThrowSystem(path, "mkstemp in " + dir.string());
  tmp_ = name.data();
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void AtomicFileWriter::Fail(const std::string& call) {
  const int saved = errno;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  errno = saved;
  ThrowSystem(path_, call);
}

void AtomicFileWriter::Append(std::span<const char> bytes) {
  NFP_CHECK(fd_ >= 0);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail("write");
    }
    done += static_cast<size_t>(n);
  }
  written_ += bytes.size();
}

void AtomicFileWriter::Commit() {
  NFP_CHECK(fd_ >= 0);
  if (::fchmod(fd_, 0644) != 0) Fail("fchmod");
  if (::fsync(fd_) != 0) Fail("fsync");
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int saved = errno;
    ::unlink(tmp_.c_str());
    errno = saved;
    ThrowSystem(path_, "close");
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp_.c_str());
    errno = saved;
    ThrowSystem(path_, "rename");
  }
  const std::filesystem::path dir = path_.has_parent_path() ? path_.parent_path() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);  // best effort: some filesystems refuse fsync on directories
    ::close(dfd);
  }
}

void WriteFileAtomic(const std::filesystem::path& path, std::span<const char> bytes) {
  AtomicFileWriter writer(path);
  writer.Append(bytes);
  writer.Commit();
}

std::string ReadFile(const std::filesystem::path& path, uint64_t max_bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error({.file = path.string(), .rule = "cannot open for reading"});
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error({.file = path.string(), .rule = "cannot determine the file size"});
  if (static_cast<uint64_t>(size) > max_bytes) {
    throw Error({.file = path.string(),
                 .value = std::to_string(size) + " bytes",
                 .rule = "larger than the limit of " + std::to_string(max_bytes) + " bytes"});
  }
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) throw Error({.file = path.string(), .rule = "read failed"});
  return bytes;
}

StagingDirectory::StagingDirectory(const std::filesystem::path& path, std::string what)
    : target_(path), what_(std::move(what)) {
  const std::filesystem::path absolute = std::filesystem::absolute(path);
  staging_ = absolute.parent_path() / ("." + absolute.filename().string() + ".partial");
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
  std::filesystem::create_directories(staging_);
}

StagingDirectory::~StagingDirectory() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

void StagingDirectory::Commit() {
  std::error_code ec;
  std::filesystem::remove(target_, ec);  // an empty directory, if it was there
  std::filesystem::rename(staging_, target_, ec);
  if (ec) throw Error({.file = target_.string(), .rule = "cannot move " + what_ + " into place: " + ec.message()});
  committed_ = true;
}

}  // namespace nfp
