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

// Limits a reader enforces before allocating (docs/wlf-format.md, "Limits").
inline constexpr uint32_t kWlfMaxSections = 64;
inline constexpr uint64_t kWlfMaxFileBytes = uint64_t{4} << 30;  // ReadWlf refuses larger files
inline constexpr uint32_t kWlfMaxNameBytes = 256;                // patch name
inline constexpr uint32_t kWlfMaxUnitsBytes = 64;                // units string
inline constexpr uint64_t kWlfMaxHeadBytes = 8192;               // HEAD raw size
// zstd's format cannot expand more than 128 KiB per 4-byte RLE block (32768:1,
// its smallest block); a section whose raw size claims more is corrupt,
// whatever its checksum says. Bounds every allocation by a multiple of the
// file size.
inline constexpr uint64_t kWlfMaxZstdExpansion = 32768;

// Section flags.
inline constexpr uint32_t kWlfFlagZstd = 1u << 0;      // stored bytes are one zstd frame
inline constexpr uint32_t kWlfFlagOptional = 1u << 1;  // a reader that does not know the tag skips it

// The file's bytes. zstd_level in [1, 22], or 0: TOPO and VALS stored
// uncompressed (flag 0, as the format allows), the same file a zstd-less
// reader parses (nfp view sends these to the page's WebAssembly renderer).
std::string SerializeWlf(const CompressedLightField& field, int zstd_level = 19);

// Parses a .wlf image. Throws nfp::Error naming `source` (a path, for
// messages) and the section for anything truncated, corrupt, inconsistent,
// over a limit, or of a newer format version. The result's
// stats().file_bytes is bytes.size().
CompressedLightField ParseWlf(std::string_view bytes, const std::string& source);

// Atomic write (field.stats().file_bytes is not touched). Returns the size.
uint64_t WriteWlf(const std::filesystem::path& path, const CompressedLightField& field,
                  int zstd_level = 19);
CompressedLightField ReadWlf(const std::filesystem::path& path);

}  // namespace nfp::codec
