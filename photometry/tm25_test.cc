#include "nfp/photometry/tm25.h"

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

// Little-endian fields read at the offsets the standard's layout gives
// (docs/photometry.md), independently of the parser.
int32_t I32At(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return static_cast<int32_t>(v);
}
float F32At(const std::string& b, size_t at) { return std::bit_cast<float>(I32At(b, at)); }
uint64_t U64At(const std::string& b, size_t at) {
  return static_cast<uint32_t>(I32At(b, at)) | (uint64_t{static_cast<uint32_t>(I32At(b, at + 4))} << 32);
}
void SetI32At(std::string& b, size_t at, int32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<char>((static_cast<uint32_t>(v) >> (8 * i)) & 0xff);
}

Tm25Header PhotometricHeader(uint64_t rays) {
  Tm25Header h;
  h.rays = rays;
  h.luminous_flux_lm = 1000.0f;
  h.created = "2026-12-16T20:00:00Z";
  h.description[0] = "test source";
  h.description[8] = "mm";
  return h;
}

// A whole file: the header and `rays` records of 7 floats (x y z kx ky kz lm).
std::string PhotometricFile(uint64_t rays) {
  std::string bytes = WriteTm25Header(PhotometricHeader(rays));
  for (uint64_t r = 0; r < rays; ++r) {
    const float ray[7] = {float(r), 2.0f, 3.0f, 0.6f, 0.0f, 0.8f, 1000.0f / static_cast<float>(rays)};
    bytes.append(reinterpret_cast<const char*>(ray), sizeof ray);
  }
  return bytes;
}

ErrorInfo ParseError(const std::string& bytes) {
  try {
    ParseTm25Header(bytes, bytes.size(), "x.ray");
  } catch (const Error& e) {
    return e.info();
  }
  ADD_FAILURE() << "no error";
  return {};
}

TEST(Tm25, HeaderBytesLieAtTheStandardsOffsets) {
  const std::string b = PhotometricFile(3);
  ASSERT_EQ(b.size(), 36288u + 3 * 28);
  EXPECT_EQ(b.substr(0, 4), "TM25");                        // 4.7.1.1
  EXPECT_EQ(I32At(b, 4), 2013);                             // 4.7.1.2
  EXPECT_EQ(I32At(b, 8), 0);                                // 4.7.1.3 simulation
  EXPECT_EQ(F32At(b, 12), 1000.0f);                         // 4.7.1.4 lm
  EXPECT_TRUE(std::isnan(F32At(b, 16)));                    // 4.7.1.5 W unknown
  EXPECT_EQ(U64At(b, 20), 3u);                              // 4.7.1.6
  EXPECT_EQ(std::string(b.c_str() + 28), "2026-12-16T20:00:00Z");  // 4.7.1.7, NUL-padded to 28
  EXPECT_EQ(b[55], '\0');
  EXPECT_EQ(I32At(b, 60), 0);                               // 4.7.1.9 no spectral data
  for (size_t at : {76, 80, 84}) EXPECT_EQ(I32At(b, at), 0) << at;  // 4.7.1.13-15
  for (size_t at = 88; at < 256; ++at) ASSERT_EQ(b[at], '\0') << at;  // 4.7.1.16 reserved
  const int32_t flags[8] = {1, 1, 0, 0, 1, 0, 0, 0};        // 4.7.2: position, direction, luminous flux
  for (int i = 0; i < 8; ++i) EXPECT_EQ(I32At(b, 256 + 4 * i), flags[i]) << i;
  EXPECT_EQ(I32At(b, 288), 't');                            // 4.7.3.1 in UTF-32LE
  EXPECT_EQ(I32At(b, 288 + 4 * 11), 0);                     // NUL after "test source"
  EXPECT_EQ(I32At(b, 288 + 8 * 4000), 'm');                 // 4.7.3.9
  EXPECT_EQ(F32At(b, 36288 + 28), 1.0f);                    // ray 1's x
}

TEST(Tm25, RoundTripsItsHeader) {
  const std::string b = PhotometricFile(5);
  const Tm25Header h = ParseTm25Header(b, b.size(), "x.ray");
  EXPECT_EQ(h.rays, 5u);
  EXPECT_EQ(h.luminous_flux_lm, 1000.0f);
  EXPECT_TRUE(std::isnan(h.radiant_flux_w));
  EXPECT_EQ(h.created, "2026-12-16T20:00:00Z");
  EXPECT_EQ(h.description[0], "test source");
  EXPECT_EQ(h.description[8], "mm");
  EXPECT_EQ(h.columns(), 7);
  EXPECT_EQ(h.luminous_flux_column(), 6);
  EXPECT_EQ(h.ray_offset, 36288u);
  Tm25Header rgb = PhotometricHeader(2);
  rgb.tristimulus = true;
  const Tm25Header back = ParseTm25Header(WriteTm25Header(rgb), 36288 + 2 * 36, "rgb.ray");
  EXPECT_TRUE(back.tristimulus);
  EXPECT_EQ(back.columns(), 9);
  EXPECT_EQ(back.tristimulus_x_column(), 7);
}

// The layout of another writer: a spectral table (identifier 3) and an
// additional column. The ams OSRAM files the public TM-25 readers were
// checked against hold one 51-point table and start their rays at 36704
// (36288 + 4 + 51 x 8 = 36700, padded to a multiple of 32 bytes).
TEST(Tm25, ReadsSpectralTablesColumnNamesAndTextOfOtherWriters) {
  std::string b = WriteTm25Header(PhotometricHeader(1));
  SetI32At(b, 60, 3);   // one spectral table for all rays
  SetI32At(b, 68, std::bit_cast<int32_t>(380.0f));
  SetI32At(b, 72, std::bit_cast<int32_t>(780.0f));
  SetI32At(b, 76, 1);   // 4.7.1.13
  SetI32At(b, 80, 1);   // one additional item
  SetI32At(b, 84, 8);   // 8 bytes of text: two UTF-32 characters
  std::string tail;
  auto put = [&tail](int32_t v) {
    for (int i = 0; i < 4; ++i) tail.push_back(static_cast<char>((static_cast<uint32_t>(v) >> (8 * i)) & 0xff));
  };
  put(51);
  for (int i = 0; i < 51; ++i) {
    put(std::bit_cast<int32_t>(380.0f + 8.0f * static_cast<float>(i)));
    put(std::bit_cast<int32_t>(i == 10 ? 100.0f : 1.0f));
  }
  tail.append(4, '\0');  // padding
  ASSERT_EQ(b.size() + tail.size(), 36704u);
  put('p');
  tail.append(512 - 4, '\0');
  put('o');
  put('k');
  b += tail;
  const float ray[8] = {0, 0, 0, 0, 0, 1, 2.0f, 0.5f};
  b.append(reinterpret_cast<const char*>(ray), sizeof ray);
  const Tm25Header h = ParseTm25Header(b, b.size(), "other.ray");
  EXPECT_EQ(h.ray_offset, 36704u + 512 + 8);
  ASSERT_EQ(h.spectral_tables.size(), 1u);
  EXPECT_EQ(h.spectral_tables[0].wavelength_nm.size(), 51u);
  EXPECT_EQ(h.spectral_tables[0].weight[10], 100.0f);
  ASSERT_EQ(h.column_names.size(), 1u);
  EXPECT_EQ(h.column_names[0], "p");
  EXPECT_EQ(h.text, "ok");
  EXPECT_EQ(h.columns(), 8);
}

TEST(Tm25, NamesTheClauseOffsetAndFieldOfEveryDefect) {
  const std::string good = PhotometricFile(4);
  struct Case {
    size_t at;
    int32_t value;
    std::string section, field;
  };
  for (const Case& c : {Case{0, 0x35324d54 + 1, "4.7.1.1 (offset 0)", "file type"},
                        Case{4, 2020, "4.7.1.2 (offset 4)", "file version"},
                        Case{12, std::bit_cast<int32_t>(-1.0f), "4.7.1.4 (offset 12)", "total luminous flux"},
                        Case{20, 5, "4.7.1.6 (offset 20)", "number of rays"},
                        Case{60, 7, "4.7.1.9 (offset 60)", "spectral data identifier"},
                        Case{76, 1 << 30, "4.7.1.13 (offset 76)", "number of spectral tables"},
                        Case{80, -1, "4.7.1.14 (offset 80)", "number of additional ray data items"},
                        Case{84, 6, "4.7.1.15 (offset 84)", "size of additional text block"},
                        Case{256, 0, "4.7.2.1 (offset 256)", "position flag"},
                        Case{264, 2, "4.7.2.3 (offset 264)", "radiant flux flag"},
                        Case{272, 0, "4.7.2.5 (offset 272)", "luminous flux flag"},
                        Case{284, 1, "4.7.2.8 (offset 284)", "spectrum index flag"},
                        Case{288, 0xd800, "4.7.3.1 (offset 288)", "name of light source"}}) {
    std::string bad = good;
    SetI32At(bad, c.at, c.value);
    const ErrorInfo e = ParseError(bad);
    EXPECT_EQ(e.file, "x.ray");
    EXPECT_EQ(e.section, c.section) << c.field;
    EXPECT_EQ(e.field, c.field) << c.section;
  }
  // Rays that do not fill the file: one byte short, one byte over.
  EXPECT_EQ(ParseError(good.substr(0, good.size() - 1)).field, "number of rays");
  EXPECT_EQ(ParseError(good + "x").field, "number of rays");
  // A header cut short.
  const ErrorInfo cut = ParseError(good.substr(0, 1000));
  EXPECT_EQ(cut.field, "name of light source");
  EXPECT_NE(cut.rule.find("truncated"), std::string::npos) << cut.rule;
}

TEST(Tm25, ChecksEveryRay) {
  const Tm25Header h = PhotometricHeader(1);
  const float good[7] = {1, 2, 3, 0.6f, 0, 0.8f, 1};
  CheckTm25Rays(h, good, 1, 0, "x.ray");
  for (auto [column, value] : {std::pair{0, NAN}, {5, 0.9f}, {6, -1.0f}}) {
    float bad[7];
    std::memcpy(bad, good, sizeof bad);
    bad[column] = value;
    try {
      CheckTm25Rays(h, bad, 1, 41, "x.ray");
      ADD_FAILURE() << "no error for column " << column;
    } catch (const Error& e) {
      EXPECT_EQ(e.info().field, "ray 41 column " + std::to_string(column == 5 ? 3 : column));
      EXPECT_EQ(e.info().section, "rays (offset " + std::to_string(36288 + 41 * 28) + ")");
    }
  }
}

TEST(Tm25, StreamsRaysInChunks) {
  const auto path = std::filesystem::temp_directory_path() / ("nfp_tm25_stream_" + std::to_string(::getpid()) + ".ray");
  WriteFileAtomic(path, PhotometricFile(10));
  Tm25Reader reader(path);
  EXPECT_EQ(reader.header().rays, 10u);
  std::vector<float> rays;
  std::vector<float> xs;
  while (const size_t n = reader.Read(4, &rays)) {
    EXPECT_LE(n, 4u);
    for (size_t r = 0; r < n; ++r) xs.push_back(rays[r * 7]);
  }
  ASSERT_EQ(xs.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(xs[i], float(i));
  std::filesystem::remove(path);
}

// Damaged files: any byte of the header block or the flags changed, or the
// file cut anywhere, parses or ends in nfp::Error (the fuzzer does the rest
// under the sanitizers).
TEST(Tm25, DamageSweepEndsInErrorsOnly) {
  const std::string good = PhotometricFile(2);
  std::mt19937 rng(7);
  int errors = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string bad = good;
    const size_t at = rng() % 400;
    bad[at] = static_cast<char>(rng());
    if (trial % 4 == 0) bad.resize(rng() % bad.size());
    try {
      const Tm25Header h = ParseTm25Header(bad, bad.size(), "bad.ray");
      EXPECT_EQ(h.ray_offset + h.rays * h.record_bytes(), bad.size());
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GE(errors, 500);  // a quarter of the trials cut the file: always an error
}

// The fuzzer's seeds were written by a separate writer (a few lines of
// Python following the offsets in docs/photometry.md), one of them with a
// spectral table, an additional column and text: all must parse, rays too.
TEST(Tm25, FuzzSeedsParse) {
  const std::filesystem::path dir = NFP_TM25_CORPUS_DIR;
  int seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string bytes = ReadFile(entry.path(), kTm25MaxHeaderBytes);
    const Tm25Header h = ParseTm25Header(bytes, bytes.size(), entry.path().string());
    std::vector<float> rays((bytes.size() - h.ray_offset) / 4);
    std::memcpy(rays.data(), bytes.data() + h.ray_offset, rays.size() * 4);
    CheckTm25Rays(h, rays.data(), h.rays, 0, entry.path().string());
    ++seeds;
  }
  EXPECT_GE(seeds, 3);
}

TEST(Tm25, Regressions) {
  const std::filesystem::path dir = NFP_TM25_REGRESSIONS_DIR;
  ASSERT_TRUE(std::filesystem::exists(dir));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename() == "README") continue;
    const std::string bytes = ReadFile(entry.path(), kTm25MaxHeaderBytes * 4);
    try {
      const Tm25Header h = ParseTm25Header(bytes, bytes.size(), entry.path().string());
      std::vector<float> rays((bytes.size() - h.ray_offset) / 4);
      std::memcpy(rays.data(), bytes.data() + h.ray_offset, rays.size() * 4);
      CheckTm25Rays(h, rays.data(), h.rays, 0, entry.path().string());
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace nfp::photometry
