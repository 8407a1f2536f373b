// The .wlf file: a compressed light field on disk.
//
// Little-endian throughout. Layout:
//   magic "\x89WLF\r\n\x1a\n" (8 bytes), u32 format version, u32 section count,
//   then sections, each: 4-byte tag, u32 flags, u64 stored size, u64 raw size,
//   u64 XXH64 of the stored bytes, then the stored bytes (zstd when flag 1).
// Sections: HEAD (grid, channels, colour basis, patch, units, trees,
// quantization, error account), then per tree TOPO (value and child masks)
// and VALS (coefficients: quantized integers or float32, byte-planar).
// Declared sizes are checked against limits and the file size before any
// allocation. Writes are atomic. See docs/wlf-format.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "nfp/codec/codec.h"

namespace nfp::codec {

inline constexpr uint32_t kWlfVersion = 1;

// The file's bytes. zstd_level in [1, 22].
std::string SerializeWlf(const CompressedLightField& field, int zstd_level = 19);

// Parses a .wlf image. Throws nfp::Error naming `source` (a path, for
// messages) and the section for anything truncated, corrupt, inconsistent,
// over a limit, or of a newer format version.
CompressedLightField ParseWlf(std::string_view bytes, const std::string& source);

// Atomic write; sets field.stats().file_bytes is not touched. Returns the size.
uint64_t WriteWlf(const std::filesystem::path& path, const CompressedLightField& field,
                  int zstd_level = 19);
CompressedLightField ReadWlf(const std::filesystem::path& path);

}  // namespace nfp::codec
