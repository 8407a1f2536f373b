#include "nfp/codec/wlf.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"
#include "nfp/test_support/temp_path.h"
#include "wlf_testing.h"

#if !defined(NFP_WLF_REGRESSIONS_DIR) || !defined(NFP_WLF_CORPUS_DIR)
#error "NFP_WLF_REGRESSIONS_DIR and NFP_WLF_CORPUS_DIR must name fuzz/regressions and fuzz/corpus"
#endif

namespace nfp::codec {
namespace {

using internal::RepairWlfChecksums;

struct WlfCase {
  std::string name;
  int channels;
  ColourMode colour;
  bool quantized;
};

EncodeOptions OptionsFor(const WlfCase& c) {
  EncodeOptions options;
  options.colour = c.colour;
  options.patch = BaffledLampPatch();
  if (c.quantized) {
    options.budget = Budget::RelativeRms(0.02);
    options.quantization.kind = Quantization::Kind::kBitsPerLevel;
    options.quantization.bits = 12;
  } else {
    options.budget = Budget::Lossless();
  }
  return options;
}

CompressedLightField EncodeLamp(const GridShape& shape, const WlfCase& c) {
  return CompressedLightField::Encode(BaffledLampLightField(shape, c.channels), OptionsFor(c));
}

void ExpectSameField(const CompressedLightField& a, const CompressedLightField& b) {
  EXPECT_EQ(a.shape(), b.shape());
  EXPECT_EQ(a.channels(), b.channels());
  EXPECT_EQ(a.colour_mode(), b.colour_mode());
  EXPECT_EQ(a.patch().name, b.patch().name);
  EXPECT_EQ(a.patch().origin, b.patch().origin);
  EXPECT_EQ(a.patch().tangent, b.patch().tangent);
  EXPECT_EQ(a.patch().normal, b.patch().normal);
  EXPECT_EQ(a.patch().width_m, b.patch().width_m);
  EXPECT_EQ(a.patch().height_m, b.patch().height_m);
  EXPECT_EQ(a.units(), b.units());
  EXPECT_EQ(a.coded_from_input(), b.coded_from_input());
  ASSERT_EQ(a.trees().size(), b.trees().size());
  for (size_t t = 0; t < a.trees().size(); ++t) {
    SCOPED_TRACE("tree " + std::to_string(t));
    const CoefficientTree& x = a.trees()[t];
    const CoefficientTree& y = b.trees()[t];
    EXPECT_EQ(a.tree_first_channel(t), b.tree_first_channel(t));
    EXPECT_EQ(x.channels(), y.channels());
    EXPECT_TRUE(std::ranges::equal(x.node_records(), y.node_records()));
    EXPECT_TRUE(std::ranges::equal(x.values(), y.values()));
    EXPECT_EQ(a.quantization()[t].level_step, b.quantization()[t].level_step);
  }
  const EncodeStats& s = a.stats();
  const EncodeStats& r = b.stats();
  EXPECT_EQ(s.coefficients, r.coefficients);
  EXPECT_EQ(s.nonzero_coefficients, r.nonzero_coefficients);
  EXPECT_EQ(s.kept_coefficients, r.kept_coefficients);
  EXPECT_EQ(s.nodes, r.nodes);
  EXPECT_EQ(s.data_rms, r.data_rms);
  EXPECT_EQ(s.threshold_rms, r.threshold_rms);
  EXPECT_EQ(s.quantization_rms, r.quantization_rms);
  EXPECT_EQ(s.predicted_rms, r.predicted_rms);
  EXPECT_EQ(s.predicted_relative_rms, r.predicted_relative_rms);
  EXPECT_EQ(a.Decode().data(), b.Decode().data());
}

class WlfRoundTrip : public ::testing::TestWithParam<WlfCase> {};

TEST_P(WlfRoundTrip, IsExact) {
  const WlfCase& c = GetParam();
  const CompressedLightField field = EncodeLamp(MakeGridShape(16, 8, 8, 4), c);
  if (c.quantized) {
    bool any_step = false;
    for (const TreeQuantization& q : field.quantization())
      for (double step : q.level_step) any_step |= step > 0.0;
    EXPECT_TRUE(any_step) << "the quantized case should quantize something";
  }
  const std::string bytes = SerializeWlf(field, 3);
  const CompressedLightField back = ParseWlf(bytes, "memory");
  EXPECT_EQ(back.stats().file_bytes, bytes.size());
  ExpectSameField(field, back);
  // Serialization is deterministic: the same field gives the same bytes.
  EXPECT_EQ(SerializeWlf(back, 3), bytes);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, WlfRoundTrip,
    ::testing::Values(WlfCase{"grey_separate_float", 1, ColourMode::kSeparate, false},
                      WlfCase{"grey_separate_quantized", 1, ColourMode::kSeparate, true},
                      WlfCase{"grey_joint_float", 1, ColourMode::kJoint, false},
                      WlfCase{"grey_joint_quantized", 1, ColourMode::kJoint, true},
                      WlfCase{"rgb_separate_float", 3, ColourMode::kSeparate, false},
                      WlfCase{"rgb_separate_quantized", 3, ColourMode::kSeparate, true},
                      WlfCase{"rgb_joint_float", 3, ColourMode::kJoint, false},
                      WlfCase{"rgb_joint_quantized", 3, ColourMode::kJoint, true},
                      WlfCase{"rgb_opponent_float", 3, ColourMode::kLumaOpponent, false},
                      WlfCase{"rgb_opponent_quantized", 3, ColourMode::kLumaOpponent, true},
                      WlfCase{"rgb_joint_opponent_float", 3, ColourMode::kJointOpponent, false},
                      WlfCase{"rgb_joint_opponent_quantized", 3, ColourMode::kJointOpponent, true}),
    [](const ::testing::TestParamInfo<WlfCase>& p) { return p.param.name; });

TEST(Wlf, UniformStepRoundTripsAndFileRoundTrips) {
  EncodeOptions options;
  options.colour = ColourMode::kLumaOpponent;
  options.budget = Budget::RelativeRms(0.05);
  options.quantization.kind = Quantization::Kind::kStep;
  options.quantization.step = 0.5;
  const CompressedLightField field =
      CompressedLightField::Encode(BaffledLampLightField(MakeGridShape(8, 8, 8, 8), 3), options);
  const std::filesystem::path path =
      test_support::UniqueTempPath("nfp_wlf_test_uniform_step.wlf");
  const uint64_t size = WriteWlf(path, field);
  EXPECT_EQ(size, std::filesystem::file_size(path));
  ExpectSameField(field, ReadWlf(path));
  std::filesystem::remove(path);
}

// The small file the damage tests break: 8^4, 3 channels, quantized.
const std::string& SmallFile() {
  static const std::string bytes = SerializeWlf(
      EncodeLamp(MakeGridShape(8, 8, 8, 8), {"", 3, ColourMode::kLumaOpponent, true}), 19);
  return bytes;
}

// Parses and, if that succeeds, uses the result a little: a damaged file may
// parse only where the damage hit nothing checked.
bool Parses(const std::string& bytes) {
  try {
    const CompressedLightField field = ParseWlf(bytes, "damaged");
    std::vector<float> out(static_cast<size_t>(field.channels()));
    field.Eval({0.3, 0.6, 0.5, 0.5}, Interpolation::kQuadrilinear, out.data());
    return true;
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, "damaged");
    EXPECT_FALSE(e.info().section.empty()) << e.what();
    EXPECT_FALSE(e.info().rule.empty()) << e.what();
    return false;
  }
}

TEST(WlfDamage, SmallFileIsSmall) {
  EXPECT_LT(SmallFile().size(), 16384u);  // keeps the sweeps fast
  EXPECT_TRUE(Parses(SmallFile()));
}

TEST(WlfDamage, EveryTruncationThrows) {
  const std::string& file = SmallFile();
  for (size_t n = 0; n < file.size(); ++n) {
    EXPECT_THROW(ParseWlf(std::string_view(file).substr(0, n), "truncated"), Error) << n;
  }
}

TEST(WlfDamage, AppendedBytesThrow) {
  EXPECT_THROW(ParseWlf(SmallFile() + std::string(1, '\0'), "long"), Error);
}

// Fixed-seed damage as OpenEXR's test suite does it: single-byte flips,
// scattered multi-byte flips, and windows slid across the file. Every byte is
// under a checksum or a check, so every damage must throw.
TEST(WlfDamage, SeededDamageAlwaysThrows) {
  const std::string& file = SmallFile();
  std::mt19937_64 rng(20240611);
  std::uniform_int_distribution<size_t> position(0, file.size() - 1);
  std::uniform_int_distribution<int> nonzero(1, 255);
  int damages = 0, parsed = 0;
  auto try_one = [&](const std::string& damaged) {
    ++damages;
    if (Parses(damaged)) ++parsed;
  };
  for (int i = 0; i < 2000; ++i) {  // single bytes
    std::string d = file;
    d[position(rng)] ^= static_cast<char>(nonzero(rng));
    try_one(d);
  }
  for (int i = 0; i < 1000; ++i) {  // 2 to 8 scattered bytes
    std::string d = file;
    const int n = 2 + static_cast<int>(rng() % 7);
    for (int k = 0; k < n; ++k) d[position(rng)] ^= static_cast<char>(nonzero(rng));
    if (d != file) try_one(d);
  }
  const size_t stride = std::max<size_t>(1, file.size() / 1000);
  for (size_t at = 0; at < file.size(); at += stride) {  // sliding windows of 1 to 16 bytes
    std::string d = file;
    const size_t len = std::min<size_t>(1 + rng() % 16, file.size() - at);
    for (size_t k = 0; k < len; ++k) d[at + k] ^= static_cast<char>(nonzero(rng));
    try_one(d);
  }
  EXPECT_GE(damages, 3500);
  EXPECT_EQ(parsed, 0) << "of " << damages << " damaged files";
}

// The same damage with the checksums repaired, so it reaches the validators
// of every section: each must throw or parse to a usable field.
TEST(WlfDamage, RepairedDamageThrowsOrParses) {
  const std::string& file = SmallFile();
  EXPECT_EQ(RepairWlfChecksums(file), file);
  std::mt19937_64 rng(77);
  std::uniform_int_distribution<size_t> position(0, file.size() - 1);
  std::uniform_int_distribution<int> nonzero(1, 255);
  int parsed = 0, thrown = 0;
  for (int i = 0; i < 3000; ++i) {
    std::string d = file;
    const int n = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < n; ++k) d[position(rng)] ^= static_cast<char>(nonzero(rng));
    (Parses(RepairWlfChecksums(d)) ? parsed : thrown)++;
  }
  EXPECT_GT(thrown, 0);
  RecordProperty("parsed", parsed);
}

// Byte offsets in a file SerializeWlf wrote (docs/wlf-format.md).
constexpr size_t kVersionOffset = 8;
constexpr size_t kFirstSection = 16;

TEST(WlfErrors, NotAWlfFile) {
  try {
    ParseWlf("P6\n8 8\n255\n", "image.ppm");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, "image.ppm");
    EXPECT_NE(std::string(e.what()).find("not a .wlf file"), std::string::npos) << e.what();
  }
}

TEST(WlfErrors, NewerVersionIsNamed) {
  std::string bytes = SmallFile();
  bytes[kVersionOffset] = 7;
  try {
    ParseWlf(bytes, "new.wlf");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "version");
    EXPECT_NE(std::string(e.what()).find("format version 7, this reader knows 1"),
              std::string::npos)
        << e.what();
  }
}

TEST(WlfErrors, ChecksumErrorNamesTheSection) {
  std::string bytes = SmallFile();
  bytes[kFirstSection + 32 + 3] ^= 0x10;  // inside HEAD's stored bytes
  try {
    ParseWlf(bytes, "bad.wlf");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().section, "HEAD");
    EXPECT_EQ(e.info().field, "xxh64");
  }
  bytes = SmallFile();
  bytes[bytes.size() - 5] ^= 0x10;  // inside the last VALS
  try {
    ParseWlf(bytes, "bad.wlf");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().section, "VALS");
  }
}

TEST(WlfErrors, HeadValidationNamesTheField) {
  std::string bytes = SmallFile();
  bytes[kFirstSection + 32 + 4] = 9;  // channels (after four log2 bytes)
  try {
    ParseWlf(RepairWlfChecksums(bytes), "bad.wlf");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().section, "HEAD");
    EXPECT_EQ(e.info().field, "channels");
    EXPECT_EQ(e.info().value, "9");
  }
}

TEST(WlfErrors, UnknownSectionNeedsTheOptionalFlag) {
  const std::string& file = SmallFile();
  auto with_extra = [&](uint32_t flags) {
    std::string extra = "XTRA";
    for (int i = 0; i < 4; ++i) extra += static_cast<char>((flags >> (8 * i)) & 0xffu);
    extra += std::string(8 + 8 + 8, '\0');  // empty, with a checksum the repair fills in
    std::string bytes = file + extra;
    bytes[12] = static_cast<char>(bytes[12] + 1);  // section count
    return RepairWlfChecksums(bytes);
  };
  EXPECT_NO_THROW(ParseWlf(with_extra(kWlfFlagOptional), "extra.wlf"));
  try {
    ParseWlf(with_extra(0), "extra.wlf");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().section, "XTRA");
  }
}

TEST(WlfErrors, RejectsABadZstdLevel) {
  EXPECT_THROW(SerializeWlf(ParseWlf(SmallFile(), "small"), -1), Error);
  EXPECT_THROW(SerializeWlf(ParseWlf(SmallFile(), "small"), 23), Error);
}

// Level 0 stores TOPO and VALS uncompressed (flag 0): a file the reader
// parses to the same field, larger than the zstd one, every section's flags
// word 0 (the section headers are walked as docs/wlf-format.md lays them out).
TEST(Wlf, UncompressedSectionsRoundTrip) {
  const CompressedLightField field = ParseWlf(SmallFile(), "small");
  const std::string raw = SerializeWlf(field, 0);
  ExpectSameField(field, ParseWlf(raw, "raw"));
  EXPECT_GT(raw.size(), SmallFile().size());
  auto u32 = [&](size_t at) { uint32_t v; std::memcpy(&v, raw.data() + at, 4); return v; };
  auto u64 = [&](size_t at) { uint64_t v; std::memcpy(&v, raw.data() + at, 8); return v; };
  const uint32_t sections = u32(12);
  EXPECT_EQ(sections, 1 + 2 * field.trees().size());
  size_t at = 16;
  for (uint32_t i = 0; i < sections; ++i) {
    EXPECT_EQ(u32(at + 4), 0u) << "section " << i;
    EXPECT_EQ(u64(at + 8), u64(at + 16)) << "stored size equals raw size, section " << i;
    at += 32 + u64(at + 8);
  }
  EXPECT_EQ(at, raw.size());
}

// Every input a fuzzer found: it must throw an nfp::Error or parse, as found
// and with its checksums repaired (how the harness runs it).
// The .wlf files in `dir`, sorted by name.
std::vector<std::filesystem::path> WlfFilesIn(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".wlf") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string FileBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Every committed regression input (fuzz/make_wlf_regressions.py writes one
// per defect; crashes the fuzzer finds join them) is rejected with an
// nfp::Error naming its section and rule, as found and with its checksums
// repaired, so the defect itself is caught, not only the checksum.
TEST(WlfRegressions, EveryRegressionIsRejected) {
  const std::vector<std::filesystem::path> files = WlfFilesIn(NFP_WLF_REGRESSIONS_DIR);
  ASSERT_GE(files.size(), 13u) << "fuzz/regressions/ lost its inputs";
  for (const std::filesystem::path& path : files) {
    SCOPED_TRACE(path.filename().string());
    const std::string bytes = FileBytes(path);
    EXPECT_FALSE(Parses(bytes));
    EXPECT_FALSE(Parses(RepairWlfChecksums(bytes)));
  }
}

// The fuzzer's seeds are valid files: each parses unchanged (repairing their
// checksums changes nothing), knows its own size, and evaluates.
TEST(WlfRegressions, EverySeedParses) {
  const std::vector<std::filesystem::path> files = WlfFilesIn(NFP_WLF_CORPUS_DIR);
  ASSERT_GE(files.size(), 5u) << "fuzz/corpus/ lost its seeds";
  for (const std::filesystem::path& path : files) {
    SCOPED_TRACE(path.filename().string());
    const std::string bytes = FileBytes(path);
    EXPECT_EQ(RepairWlfChecksums(bytes), bytes);
    EXPECT_TRUE(Parses(bytes));
    EXPECT_EQ(ReadWlf(path).stats().file_bytes, uint64_t{bytes.size()});
  }
}

}  // namespace
}  // namespace nfp::codec
