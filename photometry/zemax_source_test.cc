#include "nfp/photometry/zemax_source.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::photometry {
namespace {

// Little-endian fields read at the documented offsets (docs/photometry.md),
// independently of the parser.
uint32_t U32At(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}
float F32At(const std::string& b, size_t at) { return std::bit_cast<float>(U32At(b, at)); }
void SetU32At(std::string& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
void SetF32At(std::string& b, size_t at, float v) { SetU32At(b, at, std::bit_cast<uint32_t>(v)); }

ZemaxSourceHeader LumenHeader(uint32_t rays) {
  ZemaxSourceHeader h;
  h.rays = rays;
  h.description = "test source";
  h.source_flux = h.ray_set_flux = 1000.0f;
  return h;
}

// A whole file: the header and `rays` records of 7 floats (x y z l m n lm).
std::string LumenFile(uint32_t rays) {
  std::string bytes = WriteZemaxSourceHeader(LumenHeader(rays));
  for (uint32_t r = 0; r < rays; ++r) {
    const float ray[7] = {float(r), 2.0f, 3.0f, 0.6f, 0.0f, 0.8f, 1000.0f / static_cast<float>(rays)};
    bytes.append(reinterpret_cast<const char*>(ray), sizeof ray);
  }
  return bytes;
}

ErrorInfo ParseError(const std::string& bytes) {
  try {
    ParseZemaxSourceHeader(bytes, bytes.size(), "x.dat");
  } catch (const Error& e) {
    return e.info();
  }
  ADD_FAILURE() << "no error";
  return {};
}

TEST(ZemaxSource, HeaderBytesLieAtTheDocumentedOffsets) {
  ZemaxSourceHeader h = LumenHeader(3);
  h.wavelength_um = 0.55f;
  h.location[1] = 7.0f;
  h.rotation_rad[2] = 0.5f;
  std::string b = WriteZemaxSourceHeader(h);
  ASSERT_EQ(b.size(), 208u);
  EXPECT_EQ(U32At(b, 0), 1010u);                           // identifier
  EXPECT_EQ(U32At(b, 4), 3u);                              // number of rays
  EXPECT_EQ(std::string(b.c_str() + 8), "test source");    // description, NUL-padded to 100
  for (size_t at = 8 + 11; at < 108; ++at) ASSERT_EQ(b[at], '\0') << at;
  EXPECT_EQ(F32At(b, 108), 1000.0f);                       // source flux
  EXPECT_EQ(F32At(b, 112), 1000.0f);                       // ray set flux
  EXPECT_EQ(F32At(b, 116), 0.55f);                         // wavelength (um)
  for (size_t at : {120, 124, 128, 132}) EXPECT_EQ(F32At(b, at), 0.0f) << at;  // angular ranges
  EXPECT_EQ(U32At(b, 136), 4u);                            // dimension units: mm
  EXPECT_EQ(F32At(b, 144), 7.0f);                          // location y
  EXPECT_EQ(F32At(b, 160), 0.5f);                          // rotation z
  for (size_t at : {164, 168, 172}) EXPECT_EQ(F32At(b, at), 1.0f) << at;  // scale
  for (size_t at : {176, 180, 184, 188}) EXPECT_EQ(U32At(b, at), 0u) << at;  // unused
  EXPECT_EQ(U32At(b, 192), 0u);                            // ray format type: flux only
  EXPECT_EQ(U32At(b, 196), 1u);                            // flux type: lumens
  EXPECT_EQ(U32At(b, 200), 0u);                            // reserved
  EXPECT_EQ(U32At(b, 204), 0u);
}

TEST(ZemaxSource, RoundTripsItsHeader) {
  ZemaxSourceHeader h = LumenHeader(5);
  h.units = ZemaxSourceHeader::Units::kCentimetres;
  h.wavelength_um = 0.0f;
  h.inclination_deg[1] = 90.0f;
  h.azimuth_deg[1] = 360.0f;
  const std::string b = WriteZemaxSourceHeader(h);
  const ZemaxSourceHeader back = ParseZemaxSourceHeader(b, b.size() + 5 * 28, "x.dat");
  EXPECT_EQ(back.identifier, 1010);
  EXPECT_EQ(back.rays, 5u);
  EXPECT_EQ(back.description, "test source");
  EXPECT_EQ(back.source_flux, 1000.0f);
  EXPECT_EQ(back.ray_set_flux, 1000.0f);
  EXPECT_EQ(back.inclination_deg[1], 90.0f);
  EXPECT_EQ(back.azimuth_deg[1], 360.0f);
  EXPECT_EQ(back.units, ZemaxSourceHeader::Units::kCentimetres);
  EXPECT_EQ(back.millimetres_per_unit(), 10.0);
  EXPECT_EQ(back.format, ZemaxSourceHeader::Format::kFluxOnly);
  EXPECT_EQ(back.flux_type, ZemaxSourceHeader::FluxType::kLumens);
  EXPECT_EQ(back.columns(), 7);
}

// Layouts other writers use: the older identifier, a space-padded
// description (as SPEOS's converter writes), metres, spectral rays in watts.
TEST(ZemaxSource, ReadsOtherWritersLayouts) {
  std::string b = WriteZemaxSourceHeader(LumenHeader(2));
  SetU32At(b, 0, 8675309);
  std::memset(b.data() + 8, ' ', 100);
  std::memcpy(b.data() + 8, "Converted", 9);
  SetU32At(b, 136, 0);  // metres
  SetU32At(b, 192, 2);  // spectral
  SetU32At(b, 196, 0);  // watts
  SetF32At(b, 164, 0.0f);  // scale 0, as some writers leave it ("currently unused")
  for (int r = 0; r < 2; ++r) {
    const float ray[8] = {0.001f, 0.0f, 0.0f, 0.0f, 0.0f, -1.0f, 0.5f, 0.45f + 0.1f * static_cast<float>(r)};
    b.append(reinterpret_cast<const char*>(ray), sizeof ray);
  }
  const auto dir = std::filesystem::temp_directory_path() / ("nfp_zemax_other_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "spectral.dat", std::ios::binary) << b;
  ZemaxSourceReader reader(dir / "spectral.dat");
  const ZemaxSourceHeader& h = reader.header();
  EXPECT_EQ(h.identifier, 8675309);
  EXPECT_EQ(h.description, "Converted");
  EXPECT_EQ(h.units, ZemaxSourceHeader::Units::kMetres);
  EXPECT_EQ(h.millimetres_per_unit(), 1000.0);
  EXPECT_EQ(h.format, ZemaxSourceHeader::Format::kSpectral);
  EXPECT_EQ(h.flux_type, ZemaxSourceHeader::FluxType::kWatts);
  EXPECT_EQ(h.columns(), 8);
  std::vector<float> rays;
  ASSERT_EQ(reader.Read(10, &rays), 2u);
  EXPECT_EQ(rays[7], 0.45f);
  EXPECT_EQ(rays[8 + 7], 0.55f);
  EXPECT_EQ(reader.Read(10, &rays), 0u);
  std::filesystem::remove_all(dir);
}

TEST(ZemaxSource, NamesTheFieldAndOffsetOfEveryDefect) {
  struct Case {
    const char* what;
    size_t at;
    uint32_t value;
    const char* field;
    const char* section;
  };
  const Case cases[] = {
      {"identifier", 0, 1011, "identifier", "header (offset 0)"},
      {"TM-25 magic", 0, 0x35324d54, "identifier", "header (offset 0)"},
      {"ray count", 4, 4, "number of rays", "header (offset 4)"},
      {"no rays", 4, 0, "number of rays", "header (offset 4)"},
      {"negative source flux", 108, std::bit_cast<uint32_t>(-1.0f), "source flux", "header (offset 108)"},
      {"NaN ray set flux", 112, std::bit_cast<uint32_t>(std::nanf("")), "ray set flux", "header (offset 112)"},
      {"units", 136, 5, "dimension units", "header (offset 136)"},
      {"format", 192, 1, "ray format type", "header (offset 192)"},
      {"flux type", 196, 2, "flux type", "header (offset 196)"},
      {"spectral lumens", 192, 2, "flux type", "header (offset 196)"},
  };
  for (const Case& c : cases) {
    std::string b = LumenFile(3);
    SetU32At(b, c.at, c.value);
    if (std::string(c.what) == "spectral lumens") b.append(3 * 4, '\0');  // 8 floats a ray now
    const ErrorInfo e = ParseError(b);
    EXPECT_EQ(e.field, c.field) << c.what;
    EXPECT_EQ(e.section, c.section) << c.what;
    EXPECT_EQ(e.file, "x.dat") << c.what;
  }
  // Truncated header, and a file one byte longer than its rays.
  EXPECT_EQ(ParseError(LumenFile(3).substr(0, 100)).field, "header");
  const ErrorInfo longer = ParseError(LumenFile(3) + "x");
  EXPECT_EQ(longer.field, "number of rays");
  EXPECT_NE(longer.rule.find("the file holds 85 bytes of rays"), std::string::npos) << longer.rule;
}

TEST(ZemaxSource, ChecksEveryRay) {
  const ZemaxSourceHeader h = LumenHeader(1);
  auto column_of = [&](std::vector<float> ray, const ZemaxSourceHeader& header) {
    try {
      CheckZemaxSourceRays(header, ray.data(), 1, 41, "x.dat");
    } catch (const Error& e) {
      EXPECT_EQ(e.info().section, "rays (offset " + std::to_string(208 + 41 * header.record_bytes()) + ")");
      return e.info().field;
    }
    return std::string("no error");
  };
  EXPECT_EQ(column_of({0, 0, 0, 0.6f, 0, 0.8f, 1}, h), "no error");
  EXPECT_EQ(column_of({0, std::nanf(""), 0, 0.6f, 0, 0.8f, 1}, h), "ray 41 column 1");
  EXPECT_EQ(column_of({0, 0, 0, 0.6f, 0, 0.7f, 1}, h), "ray 41 column 3");
  EXPECT_EQ(column_of({0, 0, 0, 0.6f, 0, 0.8f, -1}, h), "ray 41 column 6");
  ZemaxSourceHeader spectral = h;
  spectral.format = ZemaxSourceHeader::Format::kSpectral;
  spectral.flux_type = ZemaxSourceHeader::FluxType::kWatts;
  EXPECT_EQ(column_of({0, 0, 0, 0.6f, 0, 0.8f, 1, 0.55f}, spectral), "no error");
  EXPECT_EQ(column_of({0, 0, 0, 0.6f, 0, 0.8f, 1, 0.0f}, spectral), "ray 41 column 7");
}

TEST(ZemaxSource, StreamsRaysInChunks) {
  const auto dir = std::filesystem::temp_directory_path() / ("nfp_zemax_stream_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "r.dat", std::ios::binary) << LumenFile(10);
  ZemaxSourceReader reader(dir / "r.dat");
  std::vector<float> rays;
  size_t total = 0;
  while (const size_t n = reader.Read(4, &rays)) {
    for (size_t r = 0; r < n; ++r) EXPECT_EQ(rays[r * 7], float(total + r));
    total += n;
  }
  EXPECT_EQ(total, 10u);
  std::filesystem::remove_all(dir);
}

// Seeded damage: every damaged file parses or ends in nfp::Error.
TEST(ZemaxSource, DamageSweepEndsInErrorsOnly) {
  const std::string good = LumenFile(4);
  std::mt19937 rng(7);
  int parsed = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string b = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) b[rng() % b.size()] = static_cast<char>(rng());
    if (trial % 5 == 0) b.resize(rng() % b.size());
    try {
      const ZemaxSourceHeader h = ParseZemaxSourceHeader(b, b.size(), "x.dat");
      std::vector<float> rays(h.rays * h.columns());
      std::memcpy(rays.data(), b.data() + 208, rays.size() * 4);
      CheckZemaxSourceRays(h, rays.data(), h.rays, 0, "x.dat");
      ++parsed;
    } catch (const Error&) {
    }
  }
  EXPECT_GT(parsed, 0);  // edits in ignored fields and the description still parse
}

// The fuzzer's seeds (written by tests/ray_file_check.py from the
// documented layout, not by this writer) all parse, rays too.
TEST(ZemaxSource, FuzzSeedsParse) {
  int seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(NFP_ZEMAX_CORPUS_DIR)) {
    const std::string bytes = ReadFile(entry.path(), uint64_t{1} << 20);
    const ZemaxSourceHeader h = ParseZemaxSourceHeader(bytes, bytes.size(), entry.path().string());
    std::vector<float> rays(h.rays * h.columns());
    std::memcpy(rays.data(), bytes.data() + 208, rays.size() * 4);
    CheckZemaxSourceRays(h, rays.data(), h.rays, 0, entry.path().string());
    ++seeds;
  }
  EXPECT_GE(seeds, 3);
}

TEST(ZemaxSource, Regressions) {
  const std::filesystem::path dir = NFP_ZEMAX_REGRESSIONS_DIR;
  ASSERT_TRUE(std::filesystem::exists(dir));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename() == "README") continue;
    const std::string bytes = ReadFile(entry.path(), uint64_t{1} << 22);
    try {
      const ZemaxSourceHeader h = ParseZemaxSourceHeader(bytes, bytes.size(), entry.path().string());
      std::vector<float> rays(h.rays * h.columns());
      std::memcpy(rays.data(), bytes.data() + 208, rays.size() * 4);
      CheckZemaxSourceRays(h, rays.data(), h.rays, 0, entry.path().string());
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace nfp::photometry
