#include "nfp/photometry/zemax_source.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <tuple>

#include "fail.h"
#include "ray_records.h"
#include "nfp/core/error.h"

namespace nfp::photometry {
namespace {

static_assert(std::endian::native == std::endian::little, "Zemax source files are little-endian binary32");

// Offsets of the header's fields (docs/photometry.md).
constexpr size_t kAtIdentifier = 0, kAtRays = 4, kAtDescription = 8, kAtSourceFlux = 108, kAtRaySetFlux = 112,
                 kAtWavelength = 116, kAtInclination = 120, kAtAzimuth = 128, kAtUnits = 136, kAtLocation = 140,
                 kAtRotation = 152, kAtScale = 164, kAtUnused = 176, kAtFormat = 192, kAtFluxType = 196,
                 kAtReserved = 200;

void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutF32(std::string& out, float v) { PutU32(out, std::bit_cast<uint32_t>(v)); }

uint32_t U32At(std::string_view b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}
float F32At(std::string_view b, size_t at) { return std::bit_cast<float>(U32At(b, at)); }

[[noreturn]] void FailField(const std::string& name, size_t offset, const std::string& field, const std::string& value,
                            const std::string& rule) {
  internal::FailAt(name, "header (offset " + std::to_string(offset) + ")", field, value, rule);
}

}  // namespace

double ZemaxSourceHeader::millimetres_per_unit() const {
  switch (units) {
    case Units::kMetres: return 1000.0;
    case Units::kInches: return 25.4;
    case Units::kCentimetres: return 10.0;
    case Units::kFeet: return 304.8;
    case Units::kMillimetres: return 1.0;
  }
  return 1.0;
}

std::string WriteZemaxSourceHeader(const ZemaxSourceHeader& h) {
  NFP_CHECK_LT(h.description.size(), kZemaxDescriptionBytes);
  NFP_CHECK_LT(0u, h.rays);
  std::string out;
  out.reserve(kZemaxHeaderBytes);
  PutU32(out, static_cast<uint32_t>(h.identifier));
  PutU32(out, h.rays);
  out += h.description;
  out.append(kZemaxDescriptionBytes - h.description.size(), '\0');
  for (float v : {h.source_flux, h.ray_set_flux, h.wavelength_um, h.inclination_deg[0], h.inclination_deg[1],
                  h.azimuth_deg[0], h.azimuth_deg[1]})
    PutF32(out, v);
  PutU32(out, static_cast<uint32_t>(h.units));
  for (const float* block : {h.location, h.rotation_rad, h.scale})
    for (int i = 0; i < 3; ++i) PutF32(out, block[i]);
  for (int i = 0; i < 4; ++i) PutF32(out, 0.0f);  // unused
  PutU32(out, static_cast<uint32_t>(h.format));
  PutU32(out, static_cast<uint32_t>(h.flux_type));
  PutU32(out, 0);  // reserved
  PutU32(out, 0);
  NFP_CHECK_EQ(out.size(), kZemaxHeaderBytes);
  // What the writer emits, the reader must accept.
  (void)ParseZemaxSourceHeader(out, kZemaxHeaderBytes + h.rays * h.record_bytes(), "WriteZemaxSourceHeader");
  return out;
}

ZemaxSourceHeader ParseZemaxSourceHeader(std::string_view b, uint64_t file_bytes, const std::string& name) {
  if (file_bytes < kZemaxHeaderBytes || b.size() < kZemaxHeaderBytes)
    FailField(name, std::min<uint64_t>(b.size(), file_bytes), "header", std::to_string(file_bytes) + " bytes",
              "truncated: a Zemax source file starts with a " + std::to_string(kZemaxHeaderBytes) + "-byte header");
  ZemaxSourceHeader h;
  h.identifier = static_cast<int32_t>(U32At(b, kAtIdentifier));
  if (h.identifier != kZemaxIdentifier && h.identifier != kZemaxOldIdentifier)
    FailField(name, kAtIdentifier, "identifier", std::to_string(h.identifier),
              "must be 1010 (or 8675309 in older files): not a Zemax binary source file");
  h.rays = U32At(b, kAtRays);
  // The description: up to its first NUL; ProSource and OpticStudio write
  // ASCII, anything else is shown as '?' (it never changes a ray).
  const std::string_view text = b.substr(kAtDescription, kZemaxDescriptionBytes);
  for (char c : text.substr(0, std::min(text.find('\0'), text.size())))
    h.description.push_back(c >= 32 && c <= 126 ? c : '?');
  while (!h.description.empty() && h.description.back() == ' ') h.description.pop_back();  // space-padded writers
  h.source_flux = F32At(b, kAtSourceFlux);
  h.ray_set_flux = F32At(b, kAtRaySetFlux);
  for (const auto& [at, field, value] : {std::tuple{kAtSourceFlux, "source flux", h.source_flux},
                                         std::tuple{kAtRaySetFlux, "ray set flux", h.ray_set_flux}})
    if (!(std::isfinite(value) && value >= 0.0f))
      FailField(name, at, field, std::to_string(value), "must be finite and 0 or more");
  h.wavelength_um = F32At(b, kAtWavelength);
  for (int i = 0; i < 2; ++i) {
    h.inclination_deg[i] = F32At(b, kAtInclination + 4 * i);
    h.azimuth_deg[i] = F32At(b, kAtAzimuth + 4 * i);
  }
  const uint32_t units = U32At(b, kAtUnits);
  if (units > 4)
    FailField(name, kAtUnits, "dimension units", std::to_string(units), "must be 0 (m), 1 (in), 2 (cm), 3 (ft) or 4 (mm)");
  h.units = static_cast<ZemaxSourceHeader::Units>(units);
  for (int i = 0; i < 3; ++i) {
    h.location[i] = F32At(b, kAtLocation + 4 * i);
    h.rotation_rad[i] = F32At(b, kAtRotation + 4 * i);
    h.scale[i] = F32At(b, kAtScale + 4 * i);
  }
  (void)kAtUnused;
  (void)kAtReserved;
  const int32_t format = static_cast<int32_t>(U32At(b, kAtFormat));
  if (format != 0 && format != 2)
    FailField(name, kAtFormat, "ray format type", std::to_string(format), "must be 0 (flux only) or 2 (spectral)");
  h.format = static_cast<ZemaxSourceHeader::Format>(format);
  const int32_t flux_type = static_cast<int32_t>(U32At(b, kAtFluxType));
  if (flux_type != 0 && flux_type != 1)
    FailField(name, kAtFluxType, "flux type", std::to_string(flux_type), "must be 0 (watts) or 1 (lumens)");
  h.flux_type = static_cast<ZemaxSourceHeader::FluxType>(flux_type);
  if (h.format == ZemaxSourceHeader::Format::kSpectral && h.flux_type == ZemaxSourceHeader::FluxType::kLumens)
    FailField(name, kAtFluxType, "flux type", "1", "spectral rays (ray format type 2) carry watts (flux type 0)");

  const uint64_t ray_bytes = file_bytes - kZemaxHeaderBytes;
  if (h.rays == 0) FailField(name, kAtRays, "number of rays", "0", "a ray file needs rays");
  if (ray_bytes != h.rays * h.record_bytes())
    FailField(name, kAtRays, "number of rays", std::to_string(h.rays),
              "declares " + std::to_string(h.rays) + " rays of " + std::to_string(h.record_bytes()) +
                  " bytes after the 208-byte header, the file holds " + std::to_string(ray_bytes) + " bytes of rays");
  return h;
}

void CheckZemaxSourceRays(const ZemaxSourceHeader& h, const float* rays, size_t count, uint64_t first,
                          const std::string& name) {
  const int n = h.columns();
  internal::CheckRayRecords(rays, count, n, first, kZemaxHeaderBytes + first * h.record_bytes(), name,
                            "the direction cosines l, m, n must make a unit vector",
                            [n](const float* ray, const auto& fail) {
                              if (ray[6] < 0.0f) fail(6, "flux must be 0 or more");
                              if (n == 8 && !(ray[7] > 0.0f)) fail(7, "wavelength (um) must be positive");
                            });
}

ZemaxSourceReader::ZemaxSourceReader(const std::filesystem::path& path) : name_(path.string()) {
  uint64_t file_bytes = 0;
  const std::string prefix = internal::OpenRayFile(path, name_, kZemaxHeaderBytes, &in_, &file_bytes);
  header_ = ParseZemaxSourceHeader(prefix, file_bytes, name_);
}

size_t ZemaxSourceReader::Read(size_t max_rays, std::vector<float>* rays) {
  return internal::ReadRayRecords(in_, name_, header_.rays, header_.columns(), max_rays, &done_, rays,
                                  [this](const float* r, size_t n, uint64_t first) {
                                    CheckZemaxSourceRays(header_, r, n, first, name_);
                                  });
}

}  // namespace nfp::photometry
