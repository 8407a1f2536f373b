// Test and fuzzing support for .wlf files (not installed, not public).
//
// Random damage almost never survives the XXH64 checksums, so on its own it
// only ever tests the checksum. RepairWlfChecksums recomputes them, so damage
// reaches the validators behind the checksum: the fuzz harness and the damage
// tests parse both the damaged bytes and their repaired form.
#pragma once

#include <xxhash.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace nfp::codec::internal {

// Returns `bytes` with the checksum of every section whose header and stored
// bytes lie inside the file recomputed; walks until the first that does not.
// Touches nothing else, so a valid file comes back unchanged.
inline std::string RepairWlfChecksums(std::string_view bytes) {
  std::string out(bytes);
  auto load = [&](size_t at, int n) {
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= uint64_t{static_cast<unsigned char>(out[at + i])} << (8 * i);
    return v;
  };
  constexpr size_t kPreamble = 16, kHeader = 32;
  if (out.size() < kPreamble) return out;
  const uint64_t count = load(12, 4);
  size_t pos = kPreamble;
  for (uint64_t s = 0; s < count && out.size() - pos >= kHeader; ++s) {
    const uint64_t stored = load(pos + 8, 8);
    if (stored > out.size() - pos - kHeader) break;
    const uint64_t sum = XXH64(out.data() + pos + kHeader, static_cast<size_t>(stored), 0);
    for (int i = 0; i < 8; ++i) out[pos + 24 + i] = static_cast<char>((sum >> (8 * i)) & 0xffu);
    pos += kHeader + static_cast<size_t>(stored);
  }
  return out;
}

}  // namespace nfp::codec::internal
