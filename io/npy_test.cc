#include "nfp/io/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/test_support/temp_path.h"

namespace nfp::io {
namespace {

namespace fs = std::filesystem;

// Any file or header bigger than these is a test bug, not a case.
constexpr uint64_t kTestReadLimit = 1 << 20;
// numpy.lib.format: ARRAY_ALIGN and GROWTH_AXIS_MAX_DIGITS.
constexpr size_t kArrayAlign = 64;
constexpr size_t kGrowthAxisMaxDigits = 21;

class NpyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = test_support::UniqueTempPath("nfp_npy_test_" + std::string(info->test_suite_name()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Path(const std::string& name) const { return dir_ / name; }
  // A plain write: hundreds of cases need no fsync each.
  fs::path WriteBytes(const std::string& name, const std::string& bytes) const {
    std::ofstream out(Path(name), std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    EXPECT_TRUE(out.good()) << Path(name);
    return Path(name);
  }

  fs::path dir_;
};

// The bytes np.save writes for `dict` (the header text up to and including
// "}", with any growth padding): magic, version, length, dict padded with
// spaces and a final '\n' so the data start on a multiple of 64, then data.
std::string NpyBytes(const std::string& dict, const std::string& data, int major = 1) {
  const size_t length_bytes = major == 1 ? 2 : 4;
  const size_t unpadded = 8 + length_bytes + dict.size() + 1;
  const std::string header = dict + std::string(kArrayAlign - unpadded % kArrayAlign, ' ') + "\n";
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  for (size_t i = 0; i < length_bytes; ++i) out += static_cast<char>((header.size() >> (8 * i)) & 0xff);
  out += header;
  EXPECT_EQ((out.size()) % kArrayAlign, 0u);
  return out + data;
}

template <typename T>
std::string RawBytes(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}

std::vector<float> Ramp(size_t n, float step) {
  std::vector<float> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<float>(i) * step;
  return out;
}

// Distinct, exactly representable values: sample index plus channel offset.
LightField MakeField(const GridShape& shape, int channels) {
  LightField field(shape, channels);
  for (size_t i = 0; i < field.data().size(); ++i) field.data()[i] = static_cast<float>(i) * 0.25f - 3.0f;
  return field;
}

std::string ErrorText(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected nfp::Error";
  return "";
}

// --- Round trips ---------------------------------------------------------

struct RoundTripCase {
  std::string name;
  int nu, nv, nk, nl, channels;
};

class NpyRoundTrip : public NpyTest, public ::testing::WithParamInterface<RoundTripCase> {};

TEST_P(NpyRoundTrip, ExactAndInTheDocumentedLayout) {
  const RoundTripCase& c = GetParam();
  const LightField field = MakeField(MakeGridShape(c.nu, c.nv, c.nk, c.nl), c.channels);
  const fs::path path = Path("field.npy");
  WriteLightFieldNpy(path, field);

  const LightField back = ReadLightFieldNpy(path);
  EXPECT_EQ(back.shape(), field.shape());
  EXPECT_EQ(back.channels(), field.channels());
  EXPECT_EQ(back.data(), field.data());

  // On disk: (Nl, Nk, Nv, Nu[, C]), u fastest, channel last.
  const NpyArray raw = ReadNpy(path);
  std::vector<int64_t> expected_shape = {c.nl, c.nk, c.nv, c.nu};
  if (c.channels > 1) expected_shape.push_back(c.channels);
  EXPECT_EQ(raw.shape, expected_shape);
  for (int l = 0; l < c.nl; ++l)
    for (int k = 0; k < c.nk; ++k)
      for (int v = 0; v < c.nv; ++v)
        for (int u = 0; u < c.nu; ++u)
          for (int ch = 0; ch < c.channels; ++ch) {
            const size_t i = ((size_t(l) * c.nk + k) * c.nv + v) * c.nu + u;
            ASSERT_EQ(raw.data[i * c.channels + ch], field.at(u, v, k, l, ch));
          }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, NpyRoundTrip,
    ::testing::Values(RoundTripCase{"Single1x1x1x1", 1, 1, 1, 1, 1},
                      RoundTripCase{"OneChannelUnequal", 8, 4, 2, 1, 1},
                      RoundTripCase{"TwoChannels", 1, 2, 4, 8, 2},
                      RoundTripCase{"ThreeChannelsUnequal", 4, 2, 8, 2, 3},
                      RoundTripCase{"FourChannels", 2, 2, 2, 2, 4},
                      RoundTripCase{"ThreeChannels1x1x1x1", 1, 1, 1, 1, 3}),
    [](const auto& test_case) { return test_case.param.name; });

TEST_F(NpyTest, GenericArraysRoundTrip) {
  const std::vector<float> points = Ramp(5 * 4, 0.5f);
  const std::vector<int64_t> points_shape = {5, 4};
  WriteNpy(Path("points.npy"), points_shape, points);
  NpyArray back = ReadNpy(Path("points.npy"));
  EXPECT_EQ(back.shape, points_shape);
  EXPECT_EQ(back.data, points);

  const std::vector<int64_t> values_shape = {7};
  WriteNpy(Path("values.npy"), values_shape, Ramp(7, 1.0f));
  back = ReadNpy(Path("values.npy"));
  EXPECT_EQ(back.shape, values_shape);
  EXPECT_EQ(back.data, Ramp(7, 1.0f));

  const std::vector<int64_t> empty_shape = {0, 4};
  WriteNpy(Path("empty.npy"), empty_shape, std::vector<float>{});
  back = ReadNpy(Path("empty.npy"));
  EXPECT_EQ(back.shape, empty_shape);
  EXPECT_TRUE(back.data.empty());

  WriteNpy(Path("scalar.npy"), std::vector<int64_t>{}, std::vector<float>{2.5f});
  back = ReadNpy(Path("scalar.npy"));
  EXPECT_TRUE(back.shape.empty());
  EXPECT_EQ(back.data, std::vector<float>{2.5f});
}

TEST_F(NpyTest, WriteRejectsAShapeThatDoesNotMatchTheData) {
  const std::vector<int64_t> shape = {3, 4};
  EXPECT_THROW(WriteNpy(Path("bad.npy"), shape, Ramp(11, 1.0f)), Error);
  const std::vector<int64_t> negative = {-1, 4};
  EXPECT_THROW(WriteNpy(Path("bad.npy"), negative, Ramp(4, 1.0f)), Error);
  EXPECT_FALSE(fs::exists(Path("bad.npy")));
}

// --- NumPy's byte format ---------------------------------------------------

TEST_F(NpyTest, ReadsNumpyBytesBuiltByHand) {
  const std::vector<float> values = Ramp(16, 0.5f);
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2, 2), }";
  // Older NumPy wrote no growth padding; newer NumPy adds it. Both must read.
  for (const std::string& text : {dict, dict + std::string(kGrowthAxisMaxDigits - 1, ' ')}) {
    const fs::path path = WriteBytes("numpy.npy", NpyBytes(text, RawBytes(values)));
    const LightField field = ReadLightFieldNpy(path);
    EXPECT_EQ(field.shape(), MakeGridShape(2, 2, 2, 2));
    ASSERT_EQ(field.channels(), 1);
    for (int l = 0; l < 2; ++l)
      for (int k = 0; k < 2; ++k)
        for (int v = 0; v < 2; ++v)
          for (int u = 0; u < 2; ++u)
            EXPECT_EQ(field.at(u, v, k, l), values[((l * 2 + k) * 2 + v) * 2 + u]);
  }
}

TEST_F(NpyTest, WritesTheBytesNumpyWrites) {
  const std::vector<float> values = Ramp(6, 1.0f);
  const std::vector<int64_t> shape = {2, 3};
  WriteNpy(Path("a.npy"), shape, values);
  const std::string expected =
      NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }" +
                   std::string(kGrowthAxisMaxDigits - 1, ' '),
               RawBytes(values));
  EXPECT_EQ(ReadFile(Path("a.npy"), kTestReadLimit), expected);
}

TEST_F(NpyTest, ReadsFormatVersions2And3) {
  const std::vector<float> values = Ramp(4, 1.0f);
  for (int major : {2, 3}) {
    const fs::path path = WriteBytes(
        "v.npy", NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }",
                          RawBytes(values), major));
    const NpyArray array = ReadNpy(path);
    EXPECT_EQ(array.shape, std::vector<int64_t>{4});
    EXPECT_EQ(array.data, values);
  }
}

TEST_F(NpyTest, ReadsFloat64AsFloat) {
  std::vector<double> values(16);
  for (size_t i = 0; i < values.size(); ++i) values[i] = 0.1 * static_cast<double>(i) - 0.7;
  const fs::path path = WriteBytes(
      "f8.npy", NpyBytes("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2, 4, 2), }",
                         RawBytes(values)));
  const LightField field = ReadLightFieldNpy(path);
  EXPECT_EQ(field.shape(), MakeGridShape(2, 4, 2, 1));
  for (size_t i = 0; i < values.size(); ++i) EXPECT_EQ(field.data()[i], static_cast<float>(values[i]));

  // Beyond float's range saturates to Inf, which a light field then rejects.
  const std::vector<double> huge = {1e300};
  const fs::path huge_path = WriteBytes(
      "huge.npy", NpyBytes("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", RawBytes(huge)));
  EXPECT_EQ(ReadNpy(huge_path).data[0], std::numeric_limits<float>::infinity());
}

// --- Rejections -----------------------------------------------------------

struct BadHeaderCase {
  std::string name;
  std::string dict;
  std::string field;  // the header key the error must name
  int elements = 16;  // floats of data after the header
};

class NpyBadHeader : public NpyTest, public ::testing::WithParamInterface<BadHeaderCase> {};

TEST_P(NpyBadHeader, IsAnErrorNamingTheKey) {
  const BadHeaderCase& c = GetParam();
  const fs::path path = WriteBytes("bad.npy", NpyBytes(c.dict, RawBytes(Ramp(c.elements, 1.0f))));
  try {
    ReadLightFieldNpy(path);
    FAIL() << "expected nfp::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, path.string());
    EXPECT_EQ(e.info().field, c.field) << e.what();
    EXPECT_FALSE(e.info().rule.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, NpyBadHeader,
    ::testing::Values(
        BadHeaderCase{"FortranOrder", "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2, 2, 2), }",
                      "fortran_order"},
        BadHeaderCase{"BigEndian", "{'descr': '>f4', 'fortran_order': False, 'shape': (2, 2, 2, 2), }",
                      "descr"},
        BadHeaderCase{"Int32", "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 2, 2, 2), }",
                      "descr"},
        BadHeaderCase{"MissingShape", "{'descr': '<f4', 'fortran_order': False, }", "shape"},
        BadHeaderCase{"MissingDescr", "{'fortran_order': False, 'shape': (2, 2, 2, 2), }", "descr"},
        BadHeaderCase{"UnknownKey",
                      "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2, 2), 'extra': 1, }",
                      "extra"},
        BadHeaderCase{"DuplicateKey",
                      "{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2, 2), }",
                      "descr"},
        BadHeaderCase{"ShapeNotATuple", "{'descr': '<f4', 'fortran_order': False, 'shape': [16], }",
                      "shape"},
        BadHeaderCase{"OneTupleWithoutComma", "{'descr': '<f4', 'fortran_order': False, 'shape': (16), }",
                      "shape"},
        BadHeaderCase{"NegativeDim", "{'descr': '<f4', 'fortran_order': False, 'shape': (-2, 2, 2, 2), }",
                      "shape"},
        BadHeaderCase{"DimTooLongForInt64",
                      "{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999, 2), }",
                      "shape"},
        BadHeaderCase{"ElementCountOverflows",
                      "{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904, 4), }",
                      "shape"},
        BadHeaderCase{"BoolMisspelt", "{'descr': '<f4', 'fortran_order': false, 'shape': (2, 2, 2, 2), }",
                      "fortran_order"},
        BadHeaderCase{"UnbalancedQuotes", "{'descr': '<f4, 'fortran_order': False, 'shape': (2, 2, 2, 2), }",
                      "header"},
        BadHeaderCase{"GarbageAfterDict", "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2, 2), } x",
                      "header"},
        BadHeaderCase{"ThreeDims", "{'descr': '<f4', 'fortran_order': False, 'shape': (4, 2, 2), }", "shape"},
        BadHeaderCase{"FiveChannels", "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 1, 1, 16), }",
                      "shape"},
        BadHeaderCase{"NotPowerOfTwo", "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 3, 2), }",
                      "shape.nv", 6},
        BadHeaderCase{"ZeroAxis", "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 0, 2, 2), }",
                      "shape.nk", 0}),
    [](const auto& test_case) { return test_case.param.name; });

TEST_F(NpyTest, BadMagicAndVersion) {
  std::string bytes = NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }",
                               RawBytes(Ramp(4, 1.0f)));
  std::string bad_magic = bytes;
  bad_magic[1] = 'X';
  try {
    ReadNpy(WriteBytes("magic.npy", bad_magic));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "magic");
  }
  std::string bad_version = bytes;
  bad_version[6] = 4;
  try {
    ReadNpy(WriteBytes("version.npy", bad_version));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "version");
    EXPECT_EQ(e.info().value, "4.0");
  }
}

TEST_F(NpyTest, EveryTruncationIsAnError) {
  const fs::path full = Path("full.npy");
  WriteLightFieldNpy(full, MakeField(MakeGridShape(2, 2, 2, 2), 1));
  const std::string bytes = ReadFile(full, kTestReadLimit);
  ASSERT_NO_THROW(ReadLightFieldNpy(full));
  for (size_t n = 0; n < bytes.size(); ++n) {
    const fs::path path = WriteBytes("cut.npy", bytes.substr(0, n));
    EXPECT_THROW(ReadLightFieldNpy(path), Error) << "length " << n;
    EXPECT_THROW(ReadNpy(path), Error) << "length " << n;
    EXPECT_THROW(ParseNpy(bytes.substr(0, n), "cut"), Error) << "length " << n;
  }
  // Cut inside the data: the message says what the header promised.
  const std::string text = ErrorText([&] { ReadNpy(WriteBytes("cut.npy", bytes.substr(0, bytes.size() - 1))); });
  EXPECT_NE(text.find("truncated"), std::string::npos) << text;
  EXPECT_NE(text.find(std::to_string(16 * sizeof(float)) + " bytes"), std::string::npos) << text;
  // And one byte too many is not silently ignored.
  EXPECT_THROW(ReadNpy(WriteBytes("long.npy", bytes + "x")), Error);
}

// The npy fuzzer's find (UBSan: memcpy to the null pointer of an empty
// vector): a shape with a zero axis parses to an empty array.
TEST_F(NpyTest, AShapeWithAZeroAxisIsAnEmptyArray) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 0), }";
  header.append(117 - header.size(), ' ');
  header += '\n';  // 10 + 118 bytes: the data starts 64-byte aligned
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8) + char(header.size() & 0xff) + char(header.size() >> 8) + header;
  const NpyArray array = ParseNpy(bytes, "empty");
  EXPECT_TRUE(array.data.empty());
  ASSERT_EQ(array.shape.size(), 2u);
  EXPECT_EQ(array.shape[1], 0);
  const NpyArray read = ReadNpy(WriteBytes("empty.npy", bytes));
  EXPECT_TRUE(read.data.empty());
}

TEST_F(NpyTest, RandomHeaderByteFlipsGiveAnErrorOrAValidArray) {
  const fs::path full = Path("full.npy");
  WriteLightFieldNpy(full, MakeField(MakeGridShape(2, 2, 2, 2), 1));
  const std::string bytes = ReadFile(full, kTestReadLimit);
  const size_t header_end = bytes.size() - 16 * sizeof(float);
  std::mt19937 rng(20240601);  // fixed seed: the same cases every run
  std::uniform_int_distribution<size_t> position(0, header_end - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> flips(1, 3);
  constexpr int kTrials = 3000;  // enough to hit every header byte several times
  constexpr int kFileEvery = 50;  // also go through the file path now and then
  int valid = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    std::string mutated = bytes;
    for (int f = flips(rng); f > 0; --f) mutated[position(rng)] = static_cast<char>(byte(rng));
    try {
      const NpyArray array = ParseNpy(mutated, "mutated");
      int64_t elements = 1;
      for (int64_t d : array.shape) elements *= d;
      EXPECT_EQ(static_cast<size_t>(elements), array.data.size());
      ++valid;
    } catch (const Error&) {
    }
    if (trial % kFileEvery == 0) {
      const fs::path path = WriteBytes("mutated.npy", mutated);
      try {
        const LightField field = ReadLightFieldNpy(path);
        EXPECT_EQ(static_cast<size_t>(field.samples() * field.channels()), field.data().size());
      } catch (const Error&) {
      }
    }
  }
  // Flips in the padding leave the file valid, so some trials must succeed.
  EXPECT_GT(valid, 0);
}

TEST_F(NpyTest, HugeDeclaredShapeWithATinyFileNamesTheSize) {
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (4096, 4096, 4096, 4096), }";
  const fs::path path = WriteBytes("huge.npy", NpyBytes(dict, RawBytes(Ramp(16, 1.0f))));
  const int64_t declared = int64_t{4096} * 4096 * 4096 * 4096 * int64_t{sizeof(float)};
  for (const std::string& text : {ErrorText([&] { ReadNpy(path); }),
                                  ErrorText([&] { ReadLightFieldNpy(path); })}) {
    EXPECT_NE(text.find(std::to_string(declared) + " bytes"), std::string::npos) << text;
    EXPECT_NE(text.find(std::to_string(16 * sizeof(float)) + " bytes"), std::string::npos) << text;
  }
}

TEST_F(NpyTest, TooManySamplesForALightField) {
  // 2^(kMaxSamplesLog2 + 1) samples, every axis within its own limit; the
  // shape check must refuse it before the data are allocated or read.
  const int64_t n = int64_t{1} << kMaxAxisLog2;
  const int64_t nk = int64_t{1} << (kMaxSamplesLog2 + 1 - 2 * kMaxAxisLog2);
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (1, " +
                           std::to_string(nk) + ", " + std::to_string(n) + ", " + std::to_string(n) + "), }";
  // A sparse file of the declared length, so the size check passes cheaply.
  const fs::path path = WriteBytes("big.npy", NpyBytes(dict, ""));
  fs::resize_file(path, fs::file_size(path) + static_cast<uint64_t>(nk * n * n) * sizeof(float));
  const std::string text = ErrorText([&] { ReadLightFieldNpy(path); });
  EXPECT_NE(text.find("2^" + std::to_string(kMaxSamplesLog2)), std::string::npos) << text;
  // A read limit below the file size refuses it before reading anything.
  EXPECT_THROW(ReadNpy(path, kTestReadLimit), Error);
}

TEST_F(NpyTest, NonFiniteSampleIsRejectedByName) {
  LightField field = MakeField(MakeGridShape(2, 2, 2, 2), 3);
  field.at(1, 0, 1, 0, 2) = std::numeric_limits<float>::quiet_NaN();
  const fs::path path = Path("nan.npy");
  WriteLightFieldNpy(path, field);
  const std::string text = ErrorText([&] { ReadLightFieldNpy(path); });
  EXPECT_NE(text.find("u=1, v=0, kappa=1, lambda=0, channel=2"), std::string::npos) << text;
  EXPECT_NE(text.find("NaN"), std::string::npos) << text;
  EXPECT_NE(text.find(path.string()), std::string::npos) << text;

  field.at(1, 0, 1, 0, 2) = std::numeric_limits<float>::infinity();
  WriteLightFieldNpy(path, field);
  EXPECT_NE(ErrorText([&] { ReadLightFieldNpy(path); }).find("Inf"), std::string::npos);
}

TEST_F(NpyTest, MissingFileIsAnError) {
  EXPECT_THROW(ReadNpy(Path("absent.npy")), Error);
  EXPECT_THROW(ReadLightFieldNpy(Path("absent.npy")), Error);
}

}  // namespace
}  // namespace nfp::io
