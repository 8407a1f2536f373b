// ANSI/IES TM-25-13 ray files: the header as the standard lays it out, a
// writer for it and a strict, streaming reader (docs/photometry.md gives the
// byte layout and its sources).
//
// A file is a 256-byte file header (4.7.1), a 32-byte known-data flags
// block (4.7.2), nine 4000-byte UTF-32LE description texts (4.7.3), the
// spectral tables padded to a multiple of 32 bytes (4.7.4), 512 bytes per
// additional column name (4.7.5), the additional text (4.7.6), then the
// rays: one little-endian binary32 per column, x y z (mm) kx ky kz first,
// then the columns the flags enable, in the standard's order.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace nfp::photometry {

// The file header, flags and description blocks: 256 + 32 + 9 x 4000.
inline constexpr uint64_t kTm25FixedBytes = 36288;
// Everything before the rays that the reader accepts: the fixed blocks and
// 1 MiB of spectral tables, column names and text (a 4000-point spectrum
// is 32 KiB), so a header is read whole without trusting its counts.
inline constexpr uint64_t kTm25MaxHeaderBytes = kTm25FixedBytes + (uint64_t{1} << 20);

struct Tm25SpectralTable {
  std::vector<float> wavelength_nm, weight;
};

struct Tm25Header {
  static constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();
  int32_t version = 2013;              // 4.7.1.2
  int32_t creation_method = 0;         // 4.7.1.3: 0 simulation, 1 measurement
  float luminous_flux_lm = kUnknown;   // 4.7.1.4: total; NaN when unknown
  float radiant_flux_w = kUnknown;     // 4.7.1.5
  uint64_t rays = 0;                   // 4.7.1.6
  std::string created;                 // 4.7.1.7: ISO 8601, at most 28 ASCII characters
  int32_t start_position = 0;          // 4.7.1.8: 0 (not specified)
  int32_t spectral_identifier = 0;     // 4.7.1.9: 0 none, 1 one wavelength, 2 per ray, 3 one table, 4 per-ray table
  float single_wavelength_nm = kUnknown, min_wavelength_nm = kUnknown, max_wavelength_nm = kUnknown;
  int32_t additional_items = 0;        // 4.7.1.14
  // 4.7.2: which columns follow x y z kx ky kz (position and direction are always there).
  bool radiant_flux = false, wavelength = false, luminous_flux = true, stokes = false, tristimulus = false,
       spectrum_index = false;
  // 4.7.3.1 to 4.7.3.9: light source name, its manufacturer, the creator of
  // the source model, the creator of the ray file, equipment or software,
  // camera, operating conditions, additional information, data reference.
  std::array<std::string, 9> description;
  std::vector<Tm25SpectralTable> spectral_tables;  // 4.7.4 (count: 4.7.1.13)
  std::vector<std::string> column_names;           // 4.7.5, additional_items of them
  std::string text;                                // 4.7.6
  uint64_t ray_offset = kTm25FixedBytes;           // where the rays start (set by the parser)

  // Floats per ray: 6, then radiant flux, wavelength, luminous flux, 6 for
  // Stokes (S1 S2 S3, polarisation ellipse x y z), tristimulus X and Z, the
  // spectrum index, the additional items.
  int columns() const;
  uint64_t record_bytes() const { return 4 * static_cast<uint64_t>(columns()); }
  int luminous_flux_column() const;  // -1 without the flag
  int tristimulus_x_column() const;  // Z is the next; -1 without the flag
};

// The header's bytes: exactly kTm25FixedBytes for a header with no spectral
// tables, column names or text (what nfp writes). NFP_CHECKs that the
// header is one the parser accepts.
std::string WriteTm25Header(const Tm25Header& header);

// Parses the header from the first bytes of a file of `file_bytes` bytes
// (`prefix`: the whole file or its first kTm25MaxHeaderBytes). Throws
// nfp::Error naming `name`, the section (the standard's clause and the byte
// offset) and the field for anything the standard or its consistency rules
// forbid, and unless the rays exactly fill the rest of the file.
Tm25Header ParseTm25Header(std::string_view prefix, uint64_t file_bytes, const std::string& name);

// Checks rays of `header`'s layout, `count` records of header.columns()
// floats starting at ray number `first` (for the message): finite values,
// unit directions (within 1e-3: float writers normalise to about 1e-7),
// non-negative fluxes. Throws nfp::Error naming the ray and the column.
void CheckTm25Rays(const Tm25Header& header, const float* rays, size_t count, uint64_t first, const std::string& name);

// Reads a ray file in chunks: memory is bounded by the chunk, whatever the
// file's size.
class Tm25Reader {
 public:
  explicit Tm25Reader(const std::filesystem::path& path);  // reads and checks the header
  const Tm25Header& header() const { return header_; }
  // Replaces *rays with up to `max_rays` checked records (header().columns()
  // floats each) and returns how many; 0 at the end.
  size_t Read(size_t max_rays, std::vector<float>* rays);

 private:
  std::string name_;
  std::ifstream in_;
  Tm25Header header_;
  uint64_t done_ = 0;
};

}  // namespace nfp::photometry
