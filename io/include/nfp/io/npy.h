// NumPy .npy files: dense light fields and the plain float arrays the CLI
// exchanges with Python (point lists, value lists).
//
// The format is NumPy's NEP 1 ("A Simple File Format for NumPy Arrays"): the
// magic "\x93NUMPY", a version byte pair (1.0, 2.0 or 3.0 are read; 1.0 is
// written), a little-endian header length (2 bytes in 1.0, 4 in 2.0 and 3.0),
// an ASCII Python dict literal {'descr': ..., 'fortran_order': ..., 'shape':
// (...), } padded with spaces and '\n', then the raw C-order data. Only
// little-endian float32 ('<f4') and float64 ('<f8', converted to float) are
// read; only '<f4' is written. The header is parsed strictly and every
// declared size is checked against the bytes actually in the file before
// anything is allocated. See docs/formats.md for the light-field layout.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "nfp/core/grid.h"

namespace nfp::io {

// At most this many elements in a generic array: a full-size light field
// (2^kMaxSamplesLog2 samples) with kMaxChannels channels.
inline constexpr int kMaxNpyElementsLog2 = kMaxSamplesLog2 + 2;
static_assert((1 << (kMaxNpyElementsLog2 - kMaxSamplesLog2)) == kMaxChannels);
// NumPy's own reader refuses longer headers by default (numpy.lib.format,
// _MAX_HEADER_SIZE); ours are under 200 bytes.
inline constexpr int64_t kMaxNpyHeaderBytes = 10000;
// Largest file ReadNpy opens by default: the fixed prefix, the longest header
// and the largest array stored as float64.
inline constexpr uint64_t kMaxNpyFileBytes =
    12 + uint64_t{kMaxNpyHeaderBytes} + (uint64_t{1} << kMaxNpyElementsLog2) * 8;

// A C-order float array. `data.size()` is the product of `shape` (1 for a
// zero-dimensional array).
struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<float> data;
};

// Reads a .npy file of dtype '<f4' or '<f8' (converted to float), C order.
// Throws nfp::Error naming the file, the header key and the broken rule for a
// bad magic, an unsupported version, a malformed header, another dtype, a
// big-endian dtype, Fortran order, a negative or overflowing shape, more than
// 2^kMaxNpyElementsLog2 elements, a file larger than `max_bytes`, or data
// bytes that differ from what the shape declares (truncated or trailing).
// Values are not checked for finiteness.
NpyArray ReadNpy(const std::filesystem::path& path, uint64_t max_bytes = kMaxNpyFileBytes);

// As ReadNpy, from bytes in memory; `name` stands for the file in errors.
NpyArray ParseNpy(std::string_view bytes, const std::string& name);

// Writes `data` (C order, product of `shape` elements, every dimension >= 0)
// as a version 1.0 '<f4' .npy with NumPy's header layout, atomically.
// Throws nfp::Error if the shape does not match the data or the write fails.
void WriteNpy(const std::filesystem::path& path, std::span<const int64_t> shape,
              std::span<const float> data);

// Reads a dense light field: shape (Nl, Nk, Nv, Nu) for one channel or
// (Nl, Nk, Nv, Nu, C) with C in [1, kMaxChannels], channel last (interleaved);
// the result is planar by channel. Each size must be a power of two within
// the limits of ValidateGridShape, checked before the data is read, and every
// sample finite. Throws nfp::Error otherwise, as ReadNpy does.
LightField ReadLightFieldNpy(const std::filesystem::path& path);

// Writes `field` as '<f4', shape (Nl, Nk, Nv, Nu) when it has one channel and
// (Nl, Nk, Nv, Nu, C) otherwise, channel last; atomically.
void WriteLightFieldNpy(const std::filesystem::path& path, const LightField& field);

}  // namespace nfp::io
