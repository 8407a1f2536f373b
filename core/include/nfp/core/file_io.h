// Reading and writing whole files safely.
//
// Writes are atomic: a temporary file in the target's directory is written,
// flushed, fsync'ed and renamed over the target, then the directory is
// fsync'ed. A failure at any step leaves the old file whole and no temporary
// behind. Reads refuse files larger than a stated limit before allocating.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace nfp {

// Atomically replaces `path` with `bytes`. Throws nfp::Error naming the path
// and the failing system call.
void WriteFileAtomic(const std::filesystem::path& path, std::span<const char> bytes);
inline void WriteFileAtomic(const std::filesystem::path& path, const std::string& bytes) {
  WriteFileAtomic(path, std::span<const char>(bytes.data(), bytes.size()));
}

// Reads all of `path`. Throws nfp::Error if it cannot be opened or read, or
// is larger than `max_bytes`.
std::string ReadFile(const std::filesystem::path& path, uint64_t max_bytes);

}  // namespace nfp
