// The Zemax OpticStudio binary "Source File" ray format, the older ray file
// of Radiant Imaging's ProSource (the Radiant/Zemax binary ray file; FRED
// imports it as "Zemax binary .dat"): a header, then one record per ray. A writer for it and a strict, streaming reader (docs/photometry.md
// gives the byte layout and its sources).
//
// The 208-byte header: int32 identifier (1010; 8675309 in older files),
// uint32 number of rays, a 100-byte description, float source flux and
// ray-set flux, wavelength (um, 0: composite), inclination and azimuth
// ranges (degrees), uint32 dimension units (0 m, 1 in, 2 cm, 3 ft, 4 mm),
// location, rotation and scale (3 floats each), 4 unused floats, int32 ray
// format type (0 flux only, 2 spectral), int32 flux type (0 W, 1 lm),
// 2 reserved int32. Then per ray x y z l m n flux (and for format 2 the
// wavelength in um), little-endian binary32.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace nfp::photometry {

inline constexpr uint64_t kZemaxHeaderBytes = 208;
inline constexpr int32_t kZemaxIdentifier = 1010;         // what OpticStudio writes today
inline constexpr int32_t kZemaxOldIdentifier = 8675309;   // older files (Zemax's sample reader accepts both)
inline constexpr size_t kZemaxDescriptionBytes = 100;

struct ZemaxSourceHeader {
  enum class Units : uint32_t { kMetres = 0, kInches = 1, kCentimetres = 2, kFeet = 3, kMillimetres = 4 };
  enum class Format : int32_t { kFluxOnly = 0, kSpectral = 2 };
  enum class FluxType : int32_t { kWatts = 0, kLumens = 1 };

  int32_t identifier = kZemaxIdentifier;
  uint32_t rays = 0;
  std::string description;      // written: at most 99 bytes and a NUL; read: up to the first NUL (100 bytes)
  float source_flux = 0.0f;     // the whole source's flux, in the flux type's unit
  float ray_set_flux = 0.0f;    // this file's share of it
  float wavelength_um = 0.0f;   // 0: composite (not one wavelength)
  float inclination_deg[2] = {0, 0}, azimuth_deg[2] = {0, 0};  // ProSource's ray-set range; 0: not given
  Units units = Units::kMillimetres;
  float location[3] = {0, 0, 0}, rotation_rad[3] = {0, 0, 0}, scale[3] = {1, 1, 1};
  Format format = Format::kFluxOnly;
  FluxType flux_type = FluxType::kLumens;

  int columns() const { return format == Format::kSpectral ? 8 : 7; }
  uint64_t record_bytes() const { return 4 * static_cast<uint64_t>(columns()); }
  double millimetres_per_unit() const;  // what a position times gives mm
};

// The header's 208 bytes. NFP_CHECKs that the header is one the parser accepts.
std::string WriteZemaxSourceHeader(const ZemaxSourceHeader& header);

// Parses the header of a file of `file_bytes` bytes from its first bytes
// (`prefix`, at least the header's 208 when the file has them). Checks what
// OpticStudio reads (the number of rays against the file's size, the
// dimension units, the ray format and flux types and their combination:
// spectral rays carry watts) and the identifier and fluxes (finite, 0 or
// more); the fields OpticStudio ignores (wavelength, angular ranges,
// location, rotation, scale, unused, reserved) are kept as they are. Throws
// nfp::Error naming `name`, the field with its byte offset, and the rule.
ZemaxSourceHeader ParseZemaxSourceHeader(std::string_view prefix, uint64_t file_bytes, const std::string& name);

// Checks `count` records of `header`'s layout starting at ray number
// `first`: finite values, unit directions (within 1e-3), flux 0 or more,
// wavelengths positive. Throws nfp::Error naming the ray and the column.
void CheckZemaxSourceRays(const ZemaxSourceHeader& header, const float* rays, size_t count, uint64_t first,
                          const std::string& name);

// Reads a source file in chunks: memory is bounded by the chunk.
class ZemaxSourceReader {
 public:
  explicit ZemaxSourceReader(const std::filesystem::path& path);  // reads and checks the header
  const ZemaxSourceHeader& header() const { return header_; }
  // Replaces *rays with up to `max_rays` checked records (header().columns()
  // floats each, positions in the file's units) and returns how many; 0 at the end.
  size_t Read(size_t max_rays, std::vector<float>* rays);

 private:
  std::string name_;
  std::ifstream in_;
  ZemaxSourceHeader header_;
  uint64_t done_ = 0;
};

}  // namespace nfp::photometry
