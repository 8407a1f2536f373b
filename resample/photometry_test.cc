#include "nfp/resample/photometry.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "nfp/acquisition/sensor.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"

namespace nfp::resample {
namespace {

namespace fs = std::filesystem;
using acquisition::CaptureFrame;
using acquisition::PixelFormat;

acquisition::CameraIntrinsics SmallCamera() {
  acquisition::CameraIntrinsics c;
  c.width_px = 96;
  c.height_px = 64;
  c.fx = c.fy = 100;
  c.cx = 47.5;
  c.cy = 31.5;
  c.distortion[0] = -0.1;
  return c;
}

acquisition::CaptureManifest SmallManifest(PixelFormat format) {
  acquisition::CaptureManifest m;
  m.directory = fs::temp_directory_path();
  m.sensor.bit_depth = 12;
  m.sensor.full_well_e = 10500;
  m.sensor.gain_e_per_dn = 2.6;
  m.sensor.read_noise_e = 2.4;
  m.sensor.black_level_dn = 64;
  m.sensor.responsivity = 150;
  m.sensor.vignetting_v1 = -0.1;
  m.png_sample_shift = 16 - m.sensor.bit_depth;
  m.channels = {"Y"};
  m.luminance_format = format;
  return m;
}

// Radiance spanning 6 decades across the image, log-uniform by pixel.
std::vector<float> Ramp(int w, int h, double lo, double hi) {
  std::vector<float> r(static_cast<size_t>(w) * h);
  for (size_t i = 0; i < r.size(); ++i) {
    r[i] = static_cast<float>(lo * std::pow(hi / lo, double(i) / double(r.size() - 1)));
  }
  return r;
}

class Merge : public ::testing::TestWithParam<PixelFormat> {};

// Frames exposed by the simulator's own sensor model (acquisition::ExposeToDn
// / ExposeToFloat), merged: the normalised residuals (L_hat - L) / sigma over
// many pixels must have RMS 1 and mean 0 if the noise model and the weights
// are right. 6144 pixels: the RMS of a chi with that many degrees of freedom
// is within 2 % of 1 at 2 sigma; 6 % allows the Gaussian approximation of
// Poisson noise at low counts and the rounding of DN.
TEST_P(Merge, NormalisedResidualsHaveUnitRms) {
  constexpr double kUnitRmsTolerance = 0.06;
  constexpr double kMeanTolerance = 0.05;  // bias in sigmas
  const acquisition::CaptureManifest m = SmallManifest(GetParam());
  const acquisition::CameraIntrinsics cam = SmallCamera();
  const Photometry photometry(m, cam);
  const int w = cam.width_px, h = cam.height_px;
  // 1 to 1e6 cd/m^2 behind a 4-step x32 bracket.
  const std::vector<float> truth = Ramp(w, h, 1.0, 1e6);
  const std::vector<double> exposures = {3e-6, 9.6e-5, 3.072e-3, 9.8304e-2};
  std::vector<FrameDn> frames;
  for (size_t e = 0; e < exposures.size(); ++e) {
    FrameDn f{w, h, 1, {}};
    if (GetParam() == PixelFormat::kPng16) {
      const auto dn = acquisition::ExposeToDn(truth, w, h, cam, m.sensor, exposures[e], 100 + e);
      f.dn.assign(dn.begin(), dn.end());
    } else {
      f.dn = acquisition::ExposeToFloat(truth, w, h, cam, m.sensor, exposures[e], 100 + e);
    }
    frames.push_back(std::move(f));
  }
  const RadianceImage r = photometry.Merge(frames, exposures);
  EXPECT_EQ(r.saturated_px, 0);
  double z2 = 0, z = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const double zi = (r.radiance[i] - truth[i]) / std::sqrt(r.variance[i]);
    z += zi;
    z2 += zi * zi;
  }
  const double n = static_cast<double>(truth.size());
  EXPECT_NEAR(std::sqrt(z2 / n), 1.0, kUnitRmsTolerance);
  EXPECT_NEAR(z / n, 0.0, kMeanTolerance);
}

INSTANTIATE_TEST_SUITE_P(Formats, Merge, ::testing::Values(PixelFormat::kPng16, PixelFormat::kExrFloat),
                         [](const ::testing::TestParamInfo<PixelFormat>& p) {
                           return p.param == PixelFormat::kPng16 ? std::string("png") : std::string("exr");
                         });

TEST(Photometry, SaturatedInEveryFrameIsUnusableAndShortFramesTakeOver) {
  const acquisition::CaptureManifest m = SmallManifest(PixelFormat::kPng16);
  const acquisition::CameraIntrinsics cam = SmallCamera();
  const Photometry photometry(m, cam);
  const int w = cam.width_px, h = cam.height_px;
  const std::vector<float> truth(static_cast<size_t>(w) * h, 2e5f);
  // 2e5 cd/m^2 saturates 1 ms (3e7 e) but not 0.1 ms... nor is anything usable at 1 ms alone.
  const std::vector<double> exposures = {1e-4, 1e-3};
  std::vector<FrameDn> frames;
  for (size_t e = 0; e < exposures.size(); ++e) {
    const auto dn = acquisition::ExposeToDn(truth, w, h, cam, m.sensor, exposures[e], 7 + e);
    frames.push_back({w, h, 1, std::vector<float>(dn.begin(), dn.end())});
  }
  // 2e5 * 150 * 1e-4 = 3000 e: usable; 30000 e at 1 ms: clipped.
  const RadianceImage both = photometry.Merge(frames, exposures);
  EXPECT_EQ(both.saturated_px, 0);
  const size_t centre = static_cast<size_t>(h / 2) * w + w / 2;
  EXPECT_NEAR(both.radiance[centre], 2e5, 5 * std::sqrt(both.variance[centre]));
  const RadianceImage long_only = photometry.Merge({frames[1]}, {exposures[1]});
  EXPECT_EQ(long_only.saturated_px, int64_t{w} * h);
  EXPECT_FALSE(long_only.Valid(0, w / 2, h / 2));
  EXPECT_TRUE(std::isinf(long_only.variance[centre]));
}

class FrameErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nfp_photometry_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  CaptureFrame Frame(const std::string& name) { return {name, dir_ / name, 0.01}; }
  // Expects ReadFrameDn to throw an nfp::Error naming the file.
  void ExpectError(const CaptureFrame& f, PixelFormat format, int channels = 1) {
    try {
      ReadFrameDn(f, format, 4, 96, 64, channels);
      ADD_FAILURE() << "accepted " << f.file;
    } catch (const Error& e) {
      EXPECT_EQ(e.info().file, f.path.string()) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(FrameErrors, MissingTruncatedWrongSizeAndNonFiniteFramesNameTheFile) {
  ExpectError(Frame("missing.png"), PixelFormat::kPng16);
  std::vector<uint16_t> px(96 * 64, 1000 << 4);
  io::WritePng16(dir_ / "good.png", px.data(), 96, 64, 1);
  EXPECT_EQ(ReadFrameDn(Frame("good.png"), PixelFormat::kPng16, 4, 96, 64, 1).dn[5], 1000.0f);
  ExpectError(Frame("good.png"), PixelFormat::kPng16, 3);  // wrong channel count
  io::WritePng16(dir_ / "small.png", px.data(), 64, 48, 1);
  ExpectError(Frame("small.png"), PixelFormat::kPng16);
  const std::string bytes = ReadFile(dir_ / "good.png", 1 << 20);
  WriteFileAtomic(dir_ / "truncated.png", bytes.substr(0, bytes.size() / 2));
  ExpectError(Frame("truncated.png"), PixelFormat::kPng16);
  WriteFileAtomic(dir_ / "garbage.exr", std::string(1000, 'x'));
  ExpectError(Frame("garbage.exr"), PixelFormat::kExrFloat);
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    std::vector<float> f(96 * 64, 100.0f);
    f[96 * 10 + 20] = bad;
    io::WriteImage(dir_ / "bad.exr", f.data(), 96, 64, 1, false);
    ExpectError(Frame("bad.exr"), PixelFormat::kExrFloat);
  }
}

}  // namespace
}  // namespace nfp::resample
