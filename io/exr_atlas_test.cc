#include "nfp/io/exr_atlas.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/test_support/temp_path.h"
#include "nfp/io/image.h"
#include "nfp/io/npy.h"

namespace nfp::io {
namespace {

namespace fs = std::filesystem;

// Half of one 16-bit PNG level: the worst-case rounding error of quantisation.
constexpr float kPngHalfLevel = 0.5f / 65535.0f;

class ExrTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) c = (c == '/') ? '_' : c;
    dir_ = test_support::UniqueTempPath("nfp_exr_test_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Path(const std::string& name) const { return dir_ / name; }
  int FilesInDir() const {
    int n = 0;
    for (const auto& entry : fs::directory_iterator(dir_)) n += entry.is_regular_file();
    return n;
  }

  fs::path dir_;
};

LightField MakeField(const GridShape& shape, int channels) {
  LightField field(shape, channels);
  for (size_t i = 0; i < field.data().size(); ++i) {
    // Not exactly representable in half: a half round trip would show.
    field.data()[i] = static_cast<float>(i) * 0.001f + 1.0f / 3.0f;
  }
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

// Writes an EXR directly through OpenImageIO, with `grid` as the nfp:grid
// attribute unless it is empty.
void WriteRawExr(const fs::path& path, int width, int height, int channels, const std::string& grid,
                 float fill = 0.5f) {
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = AtlasChannelNames(channels);
  if (!grid.empty()) spec.attribute(kExrGridAttribute, grid);
  const std::vector<float> pixels(size_t(width) * height * channels, fill);
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out) << OIIO::geterror();
  ASSERT_TRUE(out->open(path.string(), spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

struct AtlasCase {
  std::string name;
  int nu, nv, nk, nl, channels;
};

class ExrRoundTrip : public ExrTest, public ::testing::WithParamInterface<AtlasCase> {};

TEST_P(ExrRoundTrip, ExactForFloat32) {
  const AtlasCase& c = GetParam();
  const LightField field = MakeField(MakeGridShape(c.nu, c.nv, c.nk, c.nl), c.channels);
  const fs::path path = Path("atlas.exr");
  WriteLightFieldExr(path, field);
  EXPECT_EQ(FilesInDir(), 1);  // no temporary left behind

  const LightField back = ReadLightFieldExr(path);
  EXPECT_EQ(back.shape(), field.shape());
  EXPECT_EQ(back.channels(), field.channels());
  EXPECT_EQ(back.data(), field.data());
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, ExrRoundTrip,
    ::testing::Values(AtlasCase{"Single1x1x1x1", 1, 1, 1, 1, 1},
                      AtlasCase{"OneChannelUnequal", 8, 4, 2, 1, 1},
                      AtlasCase{"TwoChannels", 2, 4, 1, 2, 2},
                      AtlasCase{"ThreeChannelsUnequal", 4, 2, 8, 2, 3},
                      AtlasCase{"FourChannels", 2, 2, 2, 4, 4}),
    [](const auto& test_case) { return test_case.param.name; });

TEST_F(ExrTest, PixelsFollowTheBlockLayout) {
  const GridShape shape = MakeGridShape(4, 2, 2, 8);
  const LightField field = MakeField(shape, 3);
  const fs::path path = Path("atlas.exr");
  WriteLightFieldExr(path, field);

  auto in = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.width, shape.nk() * shape.nu());
  ASSERT_EQ(spec.height, shape.nl() * shape.nv());
  ASSERT_EQ(spec.nchannels, 3);
  EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(spec.get_string_attribute(kExrGridAttribute), "4 2 2 8");
  EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
  EXPECT_EQ(spec.channel_name(0), "R");
  EXPECT_EQ(spec.channel_name(1), "G");
  EXPECT_EQ(spec.channel_name(2), "B");
  std::vector<float> pixels(size_t(spec.width) * spec.height * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, pixels.data())) << in->geterror();
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x)
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(pixels[(size_t(y) * spec.width + x) * 3 + c],
                  field.at(x % shape.nu(), y % shape.nv(), x / shape.nu(), y / shape.nv(), c))
            << "x=" << x << " y=" << y << " c=" << c;
      }
}

TEST_F(ExrTest, MissingGridAttributeIsAnError) {
  const fs::path path = Path("plain.exr");
  WriteRawExr(path, 4, 4, 1, "");
  try {
    ReadLightFieldExr(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, path.string());
    EXPECT_EQ(e.info().field, kExrGridAttribute);
  }
}

struct BadGridCase {
  std::string name;
  std::string grid;
};

class ExrBadGrid : public ExrTest, public ::testing::WithParamInterface<BadGridCase> {};

TEST_P(ExrBadGrid, IsAnErrorNamingTheAttribute) {
  const fs::path path = Path("bad.exr");
  WriteRawExr(path, 4, 4, 1, GetParam().grid);  // a 4 x 4 image
  try {
    ReadLightFieldExr(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, path.string());
    EXPECT_EQ(e.info().field.rfind(kExrGridAttribute, 0), 0u) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, ExrBadGrid,
                         ::testing::Values(BadGridCase{"TooFewNumbers", "2 2 2"},
                                           BadGridCase{"TooManyNumbers", "2 2 2 2 1"},
                                           BadGridCase{"NotANumber", "2 2 x 2"},
                                           BadGridCase{"TrailingText", "2 2 2 2abc"},
                                           BadGridCase{"NotPowerOfTwo", "4 3 1 1"},
                                           BadGridCase{"Negative", "-4 4 1 1"},
                                           BadGridCase{"WrongWidth", "2 2 1 2"},
                                           BadGridCase{"WrongHeight", "2 2 2 1"}),
                         [](const auto& test_case) { return test_case.param.name; });

TEST_F(ExrTest, ConsistentHandWrittenAtlasReads) {
  const fs::path path = Path("hand.exr");
  WriteRawExr(path, 4, 4, 1, "2 2 2 2", 0.25f);
  const LightField field = ReadLightFieldExr(path);
  EXPECT_EQ(field.shape(), MakeGridShape(2, 2, 2, 2));
  for (float x : field.data()) EXPECT_EQ(x, 0.25f);
}

TEST_F(ExrTest, WrongChannelNamesAreAnError) {
  const fs::path path = Path("names.exr");
  OIIO::ImageSpec spec(2, 2, 1, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"Z"};
  spec.attribute(kExrGridAttribute, "1 1 2 2");
  const std::vector<float> pixels(4, 1.0f);
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out && out->open(path.string(), spec) &&
              out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) && out->close());
  const std::string text = ErrorText([&] { ReadLightFieldExr(path); });
  EXPECT_NE(text.find("\"Y\""), std::string::npos) << text;
}

TEST_F(ExrTest, NonFiniteSampleIsRejected) {
  const fs::path path = Path("nan.exr");
  WriteRawExr(path, 2, 2, 1, "1 1 2 2", std::numeric_limits<float>::quiet_NaN());
  EXPECT_NE(ErrorText([&] { ReadLightFieldExr(path); }).find("NaN"), std::string::npos);
}

TEST_F(ExrTest, NonExrFilesAreErrors) {
  const fs::path text = Path("text.exr");
  WriteFileAtomic(text, std::string("this is not an image\n"));
  EXPECT_NE(ErrorText([&] { ReadLightFieldExr(text); }).find(text.string()), std::string::npos);

  // A real image of another format, even under an .exr name, is refused.
  const std::vector<float> pixels(4, 0.5f);
  WriteImage(Path("a.png"), pixels.data(), 2, 2, 1, false);
  fs::rename(Path("a.png"), Path("png.exr"));
  EXPECT_THROW(ReadLightFieldExr(Path("png.exr")), Error);

  // A .npy is not an atlas either.
  WriteLightFieldNpy(Path("f.npy"), MakeField(MakeGridShape(1, 1, 1, 1), 1));
  EXPECT_THROW(ReadLightFieldExr(Path("f.npy")), Error);
  EXPECT_THROW(ReadLightFieldExr(Path("absent.exr")), Error);
}

TEST_F(ExrTest, WriteIntoAMissingDirectoryIsAnErrorAndLeavesNothing) {
  EXPECT_THROW(WriteLightFieldExr(Path("no/such/dir/a.exr"), MakeField(MakeGridShape(1, 1, 1, 1), 1)),
               Error);
  EXPECT_EQ(FilesInDir(), 0);
}

// --- Plain images ----------------------------------------------------------

struct ReadBack {
  int width = 0, height = 0, channels = 0;
  OIIO::TypeDesc format;
  std::vector<float> pixels;
};

ReadBack ReadWithOiio(const fs::path& path) {
  ReadBack out;
  // Ask for the stored values: OpenImageIO would otherwise premultiply PNG colour by alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path.string(), &config);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return out;
  const OIIO::ImageSpec& spec = in->spec();
  out.width = spec.width;
  out.height = spec.height;
  out.channels = spec.nchannels;
  out.format = spec.format;
  out.pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.pixels.data()))
      << in->geterror();
  return out;
}

TEST_F(ExrTest, PngHasTheRightSizeAndQuantisation) {
  constexpr int kWidth = 5, kHeight = 3, kChannels = 3;
  std::vector<float> pixels(kWidth * kHeight * kChannels);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<float>(i) / 40.0f - 0.1f;
  const fs::path path = Path("image.PNG");  // the extension's case does not matter
  WriteImage(path, pixels.data(), kWidth, kHeight, kChannels, false);
  EXPECT_EQ(FilesInDir(), 1);
  const ReadBack back = ReadWithOiio(path);
  EXPECT_EQ(back.width, kWidth);
  EXPECT_EQ(back.height, kHeight);
  EXPECT_EQ(back.channels, kChannels);
  EXPECT_EQ(back.format, OIIO::TypeDesc::UINT16);
  for (size_t i = 0; i < pixels.size(); ++i) {
    EXPECT_NEAR(back.pixels[i], std::clamp(pixels[i], 0.0f, 1.0f), kPngHalfLevel) << i;
  }

  // Normalised: the maximum maps to the top level, the rest in proportion.
  WriteImage(path, pixels.data(), kWidth, kHeight, kChannels, true);
  const ReadBack normalised = ReadWithOiio(path);
  const float max = *std::max_element(pixels.begin(), pixels.end());
  for (size_t i = 0; i < pixels.size(); ++i) {
    EXPECT_NEAR(normalised.pixels[i], std::max(pixels[i], 0.0f) / max, kPngHalfLevel) << i;
  }
  EXPECT_EQ(*std::max_element(normalised.pixels.begin(), normalised.pixels.end()), 1.0f);
}

TEST_F(ExrTest, PngRgbaKeepsColourUnderLowAlpha) {
  const std::vector<float> pixels = {0.8f, 0.6f, 0.4f, 0.1f};
  WriteImage(Path("rgba.png"), pixels.data(), 1, 1, 4, false);
  const ReadBack back = ReadWithOiio(Path("rgba.png"));
  ASSERT_EQ(back.channels, 4);
  for (size_t i = 0; i < pixels.size(); ++i) EXPECT_NEAR(back.pixels[i], pixels[i], kPngHalfLevel) << i;
}

TEST_F(ExrTest, ExrImageIsExact) {
  constexpr int kWidth = 3, kHeight = 2;
  std::vector<float> pixels(kWidth * kHeight);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<float>(i) * 1e5f + 1.0f / 7.0f;
  WriteImage(Path("image.exr"), pixels.data(), kWidth, kHeight, 1, true);  // normalise ignored
  const ReadBack back = ReadWithOiio(Path("image.exr"));
  EXPECT_EQ(back.width, kWidth);
  EXPECT_EQ(back.height, kHeight);
  EXPECT_EQ(back.pixels, pixels);
}

TEST_F(ExrTest, ImageRejections) {
  const std::vector<float> pixels = {1.0f, std::numeric_limits<float>::quiet_NaN()};
  EXPECT_THROW(WriteImage(Path("a.bmp"), pixels.data(), 1, 1, 1, false), Error);
  EXPECT_THROW(WriteImage(Path("noext"), pixels.data(), 1, 1, 1, false), Error);
  EXPECT_THROW(WriteImage(Path("a.png"), pixels.data(), 0, 1, 1, false), Error);
  EXPECT_THROW(WriteImage(Path("a.png"), pixels.data(), 1, 1, 5, false), Error);
  const std::string text = ErrorText([&] { WriteImage(Path("a.png"), pixels.data(), 2, 1, 1, false); });
  EXPECT_NE(text.find("x=1, y=0"), std::string::npos) << text;
  EXPECT_EQ(FilesInDir(), 0);
}

}  // namespace
}  // namespace nfp::io
