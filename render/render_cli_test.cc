// End-to-end tests of `nfp render` and `nfp table1`: the binary on real files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "nfp/codec/wlf.h"
#include "nfp/core/file_io.h"
#include "nfp/core/synthetic.h"
#include "nfp/io/npy.h"
#include "nfp/test_support/run_command.h"

namespace nfp {
namespace {

namespace fs = std::filesystem;

// Lossless float32 coefficients of a double transform: a few ulps, relative.
constexpr double kLosslessRelative = 1e-5;

using Result = test_support::CommandResult;

// Runs nfp with `args`: status, and stdout and stderr together.
Result Nfp(const std::string& args) { return test_support::RunCommand(NFP_BINARY, args); }

class RenderCli : public testing::Test {
 protected:
  static constexpr double kLuminance = 500.0;
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nfp_render_cli_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // One channel, so the EXR holds the radiance itself.
    field_ = LambertianPanelLightField(MakeGridShape(4, 4, 16, 16), 1, kLuminance);
    io::WriteLightFieldNpy(dir_ / "panel.npy", field_);
    codec::EncodeOptions options;
    options.patch.width_m = 0.6;
    options.patch.height_m = 0.3;  // origin 0, T = x, N = z
    codec::WriteWlf(dir_ / "panel.wlf", codec::CompressedLightField::Encode(field_, options));
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  LightField field_;
};

TEST_F(RenderCli, PngExrAndComparison) {
  // The default camera looks at the patch centre along its normal.
  Result r = Nfp("render " + Path("panel.wlf") + " -o " + Path("v.exr") + " --size 41x31 --interp nearest");
  ASSERT_EQ(r.status, 0) << r.output;
  auto in = OIIO::ImageInput::open(Path("v.exr"));
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.width, 41);
  ASSERT_EQ(spec.height, 31);
  std::vector<float> pixels(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  ASSERT_TRUE(in->read_image(0, 0, 0, -1, OIIO::TypeDesc::FLOAT, pixels.data()));
  in->close();
  // The centre pixel sees the panel head on; the corners see background.
  EXPECT_NEAR(pixels[(15 * 41 + 20) * spec.nchannels], kLuminance, kLosslessRelative * kLuminance);
  EXPECT_EQ(pixels[0], 0.0f);

  r = Nfp("render " + Path("panel.wlf") + " -o " + Path("v.png") + " --from 0.3,0.15,1 --at 0.3,0.15,0 --up 0,1,0 --size 64x48 --exposure " +
          std::to_string(1.0 / kLuminance));
  ASSERT_EQ(r.status, 0) << r.output;
  const cv::Mat png = cv::imread(Path("v.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.type(), CV_8UC3);
  ASSERT_EQ(png.cols, 64);
  // Radiance times exposure is 1 at the centre: white.
  EXPECT_EQ(png.at<cv::Vec3b>(24, 32), cv::Vec3b(255, 255, 255));

  r = Nfp("render " + Path("panel.wlf") + " --truth " + Path("panel.npy") + " -o " + Path("cmp.png") + " --size 32x24");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("difference"), std::string::npos) << r.output;
  const cv::Mat cmp = cv::imread(Path("cmp.png"), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cmp.cols, 3 * 32 + 2 * 4);
  EXPECT_EQ(cmp.rows, 24);
}

TEST_F(RenderCli, BadArgumentsAreOneClearMessage) {
  const std::string wlf = Path("panel.wlf");
  const std::string out = Path("never.png");
  struct Case {
    std::string args;
    std::string names;  // the message must name this
  };
  const Case cases[] = {
      {"--size 0x48", "--size"},
      {"--from 0,0,1 --at 0,0,0 --up 0,0,5", "--up"},
      {"--fov-deg 190", "--fov-deg"},
      {"--interp cubic", "--interp"},
      {"--intrinsics " + wlf, "--pose"},
      {"--pose 0,0,0,0,0,1", "--intrinsics"},
      {"--truth " + Path("panel.wlf"), "--truth"},
      {"--truth " + Path("panel.npy") + " --truth " + Path("panel.npy"), "--truth"},
  };
  for (const Case& c : cases) {
    const Result r = Nfp("render " + wlf + " -o " + out + " " + c.args);
    EXPECT_EQ(r.status, 1) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find("nfp: error:"), std::string::npos) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // A bad camera file is named with its line.
  WriteFileAtomic(Path("cam.yaml"), std::string("image_width: 64\nimage_height: 48\ncamera_matrix: {rows: 3, cols: 3, dt: d, data: [1, 2]}\n"));
  Result r = Nfp("render " + wlf + " -o " + out + " --intrinsics " + Path("cam.yaml") + " --pose 0,0,0,0,0,1");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("cam.yaml:3"), std::string::npos) << r.output;
  // An unknown output format, and a file that is not a .wlf.
  r = Nfp("render " + wlf + " -o " + Path("v.bmp"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(".png"), std::string::npos) << r.output;
  r = Nfp("render " + Path("panel.npy") + " -o " + out);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("panel.npy"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(RenderCli, Table1OnATinyGridWritesItsDocument) {
  const std::string md = Path("t1.md");
  const Result r = Nfp("table1 --scenes spheres --grid 4 --truth-noise 0 --repeats 1 --threads 1 --cache " + Path("cache") +
                       " --out " + md);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string text = ReadFile(md, 1 << 20);
  EXPECT_NE(text.find("Generated by `nfp table1 --scenes spheres --truth-noise 0 --grid 4 --out " + md + "`"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("## spheres"), std::string::npos);
  EXPECT_NE(text.find("| lossless |"), std::string::npos);
  EXPECT_FALSE(fs::is_empty(Path("cache")));
  const Result bad = Nfp("table1 --scenes kitchen --grid 4 --cache " + Path("cache"));
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("kitchen"), std::string::npos) << bad.output;
  const Result grid = Nfp("table1 --scenes spheres --grid 5 --cache " + Path("cache"));
  EXPECT_EQ(grid.status, 1) << grid.output;
}

}  // namespace
}  // namespace nfp
