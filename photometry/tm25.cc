#include "nfp/photometry/tm25.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "fail.h"
#include "ray_records.h"
#include "nfp/core/error.h"

namespace nfp::photometry {
namespace {

// Ray records are copied as they lie in memory: binary32 little-endian.
static_assert(std::endian::native == std::endian::little, "TM-25 ray records are little-endian binary32");

constexpr size_t kFileHeaderBytes = 256;  // 4.7.1
constexpr size_t kFlagsBytes = 32;        // 4.7.2
constexpr size_t kTextChars = 1000;       // 4.7.3.x: UTF-32 code units each
constexpr size_t kDateBytes = 28;         // 4.7.1.7
constexpr size_t kColumnNameBytes = 512;  // 4.7.5
constexpr size_t kSpectralPadding = 32;   // 4.7.4 ends on a multiple of 32 bytes

void PutI32(std::string& out, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((u >> (8 * i)) & 0xff));
}
void PutF32(std::string& out, float v) { PutI32(out, static_cast<int32_t>(std::bit_cast<uint32_t>(v))); }
void PutU64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutText(std::string& out, const std::string& ascii, size_t units) {
  NFP_CHECK_LE(ascii.size(), units);
  for (unsigned char c : ascii) PutI32(out, c);
  out.append(4 * (units - ascii.size()), '\0');
}

// Reads the header's fields in order, naming each failure by clause and offset.
class Cursor {
 public:
  Cursor(std::string_view bytes, uint64_t file_bytes, std::string name)
      : bytes_(bytes), file_bytes_(file_bytes), name_(std::move(name)) {}

  [[noreturn]] void Fail(const std::string& clause, const std::string& field, const std::string& value,
                         const std::string& rule) const {
    internal::FailAt(name_, clause + " (offset " + std::to_string(field_start_) + ")", field, value, rule);
  }
  // For a rule about a field read earlier, at `offset`.
  [[noreturn]] void FailField(size_t offset, const std::string& clause, const std::string& field,
                              const std::string& value, const std::string& rule) {
    field_start_ = offset;
    Fail(clause, field, value, rule);
  }
  void Need(size_t n, const std::string& clause, const std::string& field) {
    field_start_ = pos_;
    if (bytes_.size() - pos_ >= n) return;
    if (bytes_.size() < file_bytes_)
      Fail(clause, field, "", "the header is larger than the " + std::to_string(kTm25MaxHeaderBytes) +
                                  " bytes this reader accepts");
    Fail(clause, field, "", "truncated: needs " + std::to_string(n) + " bytes, the file has " +
                                std::to_string(bytes_.size() - pos_) + " left");
  }
  uint32_t U32(const std::string& clause, const std::string& field) {
    Need(4, clause, field);
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    pos_ += 4;
    return v;
  }
  int32_t I32(const std::string& clause, const std::string& field) {
    return static_cast<int32_t>(U32(clause, field));
  }
  float F32(const std::string& clause, const std::string& field) { return std::bit_cast<float>(U32(clause, field)); }
  uint64_t U64(const std::string& clause, const std::string& field) {
    const uint64_t lo = U32(clause, field), hi = U32(clause, field);
    field_start_ -= 4;
    return lo | (hi << 32);
  }
  bool Flag(const std::string& clause, const std::string& field) {
    const int32_t v = I32(clause, field);
    if (v != 0 && v != 1) Fail(clause, field, std::to_string(v), "a flag must be 0 or 1");
    return v == 1;
  }
  std::string_view Bytes(size_t n, const std::string& clause, const std::string& field) {
    Need(n, clause, field);
    const std::string_view out = bytes_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  // UTF-32LE, NUL-padded, as UTF-8.
  std::string Utf32(size_t units, const std::string& clause, const std::string& field) {
    const std::string_view raw = Bytes(4 * units, clause, field);
    std::string out;
    for (size_t i = 0; i < units; ++i) {
      uint32_t c = 0;
      for (int b = 0; b < 4; ++b) c |= static_cast<uint32_t>(static_cast<unsigned char>(raw[4 * i + b])) << (8 * b);
      if (c == 0) break;
      if (c > 0x10ffff || (c >= 0xd800 && c <= 0xdfff))
        Fail(clause, field, std::to_string(c), "not a Unicode code point (character " + std::to_string(i) + ")");
      if (c < 0x80) {
        out.push_back(static_cast<char>(c));
      } else if (c < 0x800) {
        out.push_back(static_cast<char>(0xc0 | (c >> 6)));
        out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
      } else if (c < 0x10000) {
        out.push_back(static_cast<char>(0xe0 | (c >> 12)));
        out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
        out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
      } else {
        out.push_back(static_cast<char>(0xf0 | (c >> 18)));
        out.push_back(static_cast<char>(0x80 | ((c >> 12) & 0x3f)));
        out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
        out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
      }
    }
    return out;
  }
  size_t pos() const { return pos_; }
  size_t left() const { return bytes_.size() - pos_; }
  uint64_t file_bytes() const { return file_bytes_; }

 private:
  std::string_view bytes_;
  uint64_t file_bytes_;
  std::string name_;
  size_t pos_ = 0, field_start_ = 0;
};

// Zero, positive and finite, or NaN (unknown).
bool FluxOrUnknown(float v) { return std::isnan(v) || (std::isfinite(v) && v >= 0.0f); }

}  // namespace

int Tm25Header::columns() const {
  return 6 + radiant_flux + wavelength + luminous_flux + 6 * stokes + 2 * tristimulus + spectrum_index +
         additional_items;
}

int Tm25Header::luminous_flux_column() const { return luminous_flux ? 6 + radiant_flux + wavelength : -1; }

int Tm25Header::tristimulus_x_column() const {
  return tristimulus ? 6 + radiant_flux + wavelength + luminous_flux + 6 * stokes : -1;
}

std::string WriteTm25Header(const Tm25Header& h) {
  NFP_CHECK(h.spectral_tables.empty() && h.column_names.empty() && h.text.empty() && h.additional_items == 0);
  NFP_CHECK_LE(h.created.size(), kDateBytes);
  NFP_CHECK_LT(uint64_t{0}, h.rays);
  std::string out;
  out.reserve(kTm25FixedBytes);
  out += "TM25";                                  // 4.7.1.1
  PutI32(out, h.version);                         // 4.7.1.2
  PutI32(out, h.creation_method);                 // 4.7.1.3
  PutF32(out, h.luminous_flux_lm);                // 4.7.1.4
  PutF32(out, h.radiant_flux_w);                  // 4.7.1.5
  PutU64(out, h.rays);                            // 4.7.1.6
  out += h.created;                               // 4.7.1.7
  out.append(kDateBytes - h.created.size(), '\0');
  PutI32(out, h.start_position);                  // 4.7.1.8
  PutI32(out, h.spectral_identifier);             // 4.7.1.9
  PutF32(out, h.single_wavelength_nm);            // 4.7.1.10
  PutF32(out, h.min_wavelength_nm);               // 4.7.1.11
  PutF32(out, h.max_wavelength_nm);               // 4.7.1.12
  PutI32(out, 0);                                 // 4.7.1.13 spectral tables
  PutI32(out, 0);                                 // 4.7.1.14 additional items
  PutI32(out, 0);                                 // 4.7.1.15 additional text bytes
  out.append(kFileHeaderBytes - out.size(), '\0');  // 4.7.1.16 reserved
  for (bool flag : {true, true, h.radiant_flux, h.wavelength, h.luminous_flux, h.stokes, h.tristimulus,
                    h.spectrum_index})
    PutI32(out, flag ? 1 : 0);                    // 4.7.2.1 to 4.7.2.8
  for (const std::string& text : h.description) PutText(out, text, kTextChars);  // 4.7.3.1 to 4.7.3.9
  NFP_CHECK_EQ(out.size(), kTm25FixedBytes);
  // What the writer emits, the reader must accept (counts aside).
  Tm25Header check = ParseTm25Header(out, out.size() + h.rays * h.record_bytes(), "WriteTm25Header");
  (void)check;
  return out;
}

Tm25Header ParseTm25Header(std::string_view prefix, uint64_t file_bytes, const std::string& name) {
  if (prefix.size() > file_bytes) prefix = prefix.substr(0, file_bytes);
  Cursor c(prefix, file_bytes, name);
  Tm25Header h;
  const std::string_view magic = c.Bytes(4, "4.7.1.1", "file type");
  if (magic != "TM25") c.Fail("4.7.1.1", "file type", std::string(magic), "must be TM25");
  h.version = c.I32("4.7.1.2", "file version");
  if (h.version != 2013) c.Fail("4.7.1.2", "file version", std::to_string(h.version), "this reader knows TM-25-13 (2013)");
  h.creation_method = c.I32("4.7.1.3", "creation method");
  h.luminous_flux_lm = c.F32("4.7.1.4", "total luminous flux");
  if (!FluxOrUnknown(h.luminous_flux_lm))
    c.Fail("4.7.1.4", "total luminous flux", std::to_string(h.luminous_flux_lm), "must be 0, positive or NaN (unknown)");
  h.radiant_flux_w = c.F32("4.7.1.5", "total radiant flux");
  if (!FluxOrUnknown(h.radiant_flux_w))
    c.Fail("4.7.1.5", "total radiant flux", std::to_string(h.radiant_flux_w), "must be 0, positive or NaN (unknown)");
  h.rays = c.U64("4.7.1.6", "number of rays");
  const std::string_view date = c.Bytes(kDateBytes, "4.7.1.7", "file creation date");
  h.created = std::string(date.substr(0, std::min(date.find('\0'), date.size())));
  for (char ch : h.created)
    if (ch < 32 || ch > 126) c.Fail("4.7.1.7", "file creation date", h.created, "must be ASCII (ISO 8601)");
  h.start_position = c.I32("4.7.1.8", "ray start position");
  h.spectral_identifier = c.I32("4.7.1.9", "spectral data identifier");
  if (h.spectral_identifier < 0 || h.spectral_identifier > 4)
    c.Fail("4.7.1.9", "spectral data identifier", std::to_string(h.spectral_identifier), "must be 0 to 4");
  h.single_wavelength_nm = c.F32("4.7.1.10", "single wavelength");
  if (h.spectral_identifier == 1 && !(h.single_wavelength_nm > 0.0f && std::isfinite(h.single_wavelength_nm)))
    c.Fail("4.7.1.10", "single wavelength", std::to_string(h.single_wavelength_nm),
           "must be positive when the spectral data identifier is 1");
  h.min_wavelength_nm = c.F32("4.7.1.11", "minimum wavelength");
  h.max_wavelength_nm = c.F32("4.7.1.12", "maximum wavelength");
  const int32_t tables = c.I32("4.7.1.13", "number of spectral tables");
  // Each table is at least a count and one pair: 12 bytes.
  if (tables < 0 || static_cast<uint64_t>(tables) > c.left() / 12)
    c.Fail("4.7.1.13", "number of spectral tables", std::to_string(tables),
           "must be 0 or more and fit in the header (12 bytes each at least)");
  if ((h.spectral_identifier == 3 || h.spectral_identifier == 4) && tables == 0)
    c.Fail("4.7.1.13", "number of spectral tables", "0", "spectral data identifier 3 and 4 need a table");
  h.additional_items = c.I32("4.7.1.14", "number of additional ray data items");
  if (h.additional_items < 0 || static_cast<uint64_t>(h.additional_items) > c.left() / kColumnNameBytes)
    c.Fail("4.7.1.14", "number of additional ray data items", std::to_string(h.additional_items),
           "must be 0 or more and fit in the header (512 bytes of name each)");
  const int32_t text_bytes = c.I32("4.7.1.15", "size of additional text block");
  if (text_bytes < 0 || text_bytes % 4 != 0 || static_cast<uint64_t>(text_bytes) > c.left())
    c.Fail("4.7.1.15", "size of additional text block", std::to_string(text_bytes),
           "must be a non-negative multiple of 4 (UTF-32) that fits in the header");
  c.Bytes(kFileHeaderBytes - c.pos(), "4.7.1.16", "reserved");

  if (!c.Flag("4.7.2.1", "position flag")) c.Fail("4.7.2.1", "position flag", "0", "must be 1");
  if (!c.Flag("4.7.2.2", "direction flag")) c.Fail("4.7.2.2", "direction flag", "0", "must be 1");
  h.radiant_flux = c.Flag("4.7.2.3", "radiant flux flag");
  h.wavelength = c.Flag("4.7.2.4", "wavelength flag");
  h.luminous_flux = c.Flag("4.7.2.5", "luminous flux flag");
  h.stokes = c.Flag("4.7.2.6", "Stokes flag");
  h.tristimulus = c.Flag("4.7.2.7", "tristimulus flag");
  h.spectrum_index = c.Flag("4.7.2.8", "spectrum index flag");
  // The consistency rules of 4.7.2 (as the TM-25 reference readers apply
  // them), each reported at the flag it concerns: 4.7.2.k is at 252 + 4 k.
  auto flag_at = [](int k) { return kFileHeaderBytes + 4 * static_cast<size_t>(k - 1); };
  if (!h.radiant_flux && !h.luminous_flux)
    c.FailField(flag_at(5), "4.7.2.5", "luminous flux flag", "0", "a ray needs radiant or luminous flux (both flags are 0)");
  if (h.spectral_identifier == 2 && !h.wavelength)
    c.FailField(flag_at(4), "4.7.2.4", "wavelength flag", "0", "spectral data identifier 2 needs a wavelength per ray");
  if ((h.spectral_identifier == 2 || h.spectral_identifier == 4) && (!h.radiant_flux || h.luminous_flux))
    c.FailField(flag_at(5), "4.7.2.5", "luminous flux flag", std::to_string(h.luminous_flux),
                "spectral data identifiers 2 and 4 need radiant flux and no luminous flux");
  if (h.stokes && !h.radiant_flux)
    c.FailField(flag_at(6), "4.7.2.6", "Stokes flag", "1", "Stokes parameters need radiant flux");
  if (h.tristimulus && (!h.luminous_flux || h.spectral_identifier != 0))
    c.FailField(flag_at(7), "4.7.2.7", "tristimulus flag", "1",
                "tristimulus values need luminous flux and spectral data identifier 0");
  if (h.spectrum_index != (h.spectral_identifier == 4))
    c.FailField(flag_at(8), "4.7.2.8", "spectrum index flag", std::to_string(h.spectrum_index),
                "must be 1 exactly when the spectral data identifier is 4");

  static const char* const kTexts[9] = {"name of light source", "manufacturer", "creator of light source model",
                                        "creator of ray file", "equipment or software", "camera",
                                        "light source operation", "additional information", "data reference"};
  for (int i = 0; i < 9; ++i) h.description[i] = c.Utf32(kTextChars, "4.7.3." + std::to_string(i + 1), kTexts[i]);

  const size_t spectra_start = c.pos();
  for (int32_t t = 0; t < tables; ++t) {
    const std::string field = "spectral table " + std::to_string(t + 1);
    const int32_t pairs = c.I32("4.7.4", field + " point count");
    if (pairs <= 0 || static_cast<uint64_t>(pairs) > c.left() / 8)
      c.Fail("4.7.4", field + " point count", std::to_string(pairs), "must be positive and fit in the header");
    Tm25SpectralTable table;
    table.wavelength_nm.reserve(pairs);
    table.weight.reserve(pairs);
    for (int32_t i = 0; i < pairs; ++i) {
      const float wl = c.F32("4.7.4", field + " wavelength"), w = c.F32("4.7.4", field + " weight");
      if (!(wl > 0.0f && std::isfinite(wl))) c.Fail("4.7.4", field + " wavelength", std::to_string(wl), "must be positive");
      if (!(w >= 0.0f && std::isfinite(w))) c.Fail("4.7.4", field + " weight", std::to_string(w), "must be 0 or more");
      table.wavelength_nm.push_back(wl);
      table.weight.push_back(w);
    }
    h.spectral_tables.push_back(std::move(table));
  }
  const size_t spectra_bytes = c.pos() - spectra_start;
  if (spectra_bytes % kSpectralPadding != 0)
    c.Bytes(kSpectralPadding - spectra_bytes % kSpectralPadding, "4.7.4", "padding to 32 bytes");
  for (int32_t i = 0; i < h.additional_items; ++i)
    h.column_names.push_back(c.Utf32(kColumnNameBytes / 4, "4.7.5", "additional column name " + std::to_string(i + 1)));
  h.text = c.Utf32(static_cast<size_t>(text_bytes) / 4, "4.7.6", "additional text");
  h.ray_offset = c.pos();

  const uint64_t ray_bytes = c.file_bytes() - h.ray_offset;
  if (h.rays == 0) internal::FailAt(name, "4.7.1.6 (offset 20)", "number of rays", "0", "a ray file needs rays");
  if (h.rays > ray_bytes / h.record_bytes() || ray_bytes != h.rays * h.record_bytes())
    internal::FailAt(name, "4.7.1.6 (offset 20)", "number of rays", std::to_string(h.rays),
                     "declares " + std::to_string(h.rays) + " rays of " + std::to_string(h.record_bytes()) +
                         " bytes after the header's " + std::to_string(h.ray_offset) + ", the file holds " +
                         std::to_string(ray_bytes) + " bytes of rays");
  return h;
}

void CheckTm25Rays(const Tm25Header& h, const float* rays, size_t count, uint64_t first, const std::string& name) {
  const int lum = h.luminous_flux_column(), tri = h.tristimulus_x_column();
  internal::CheckRayRecords(rays, count, h.columns(), first, h.ray_offset + first * h.record_bytes(), name,
                            "the direction kx, ky, kz must be a unit vector",
                            [&](const float* ray, const auto& fail) {
                              if (h.radiant_flux && ray[6] < 0.0f) fail(6, "radiant flux must be 0 or more");
                              if (lum >= 0 && ray[lum] < 0.0f) fail(lum, "luminous flux must be 0 or more");
                              if (tri >= 0 && (ray[tri] < 0.0f || ray[tri + 1] < 0.0f))
                                fail(tri, "tristimulus X and Z must be 0 or more");
                            });
}

Tm25Reader::Tm25Reader(const std::filesystem::path& path) : name_(path.string()) {
  uint64_t file_bytes = 0;
  const std::string prefix = internal::OpenRayFile(path, name_, kTm25MaxHeaderBytes, &in_, &file_bytes);
  header_ = ParseTm25Header(prefix, file_bytes, name_);
  in_.seekg(static_cast<std::streamoff>(header_.ray_offset));
}

size_t Tm25Reader::Read(size_t max_rays, std::vector<float>* rays) {
  return internal::ReadRayRecords(in_, name_, header_.rays, header_.columns(), max_rays, &done_, rays,
                                  [this](const float* r, size_t n, uint64_t first) {
                                    CheckTm25Rays(header_, r, n, first, name_);
                                  });
}

}  // namespace nfp::photometry
