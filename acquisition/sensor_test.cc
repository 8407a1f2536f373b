#include "nfp/acquisition/sensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "nfp/acquisition/sensor_defects.h"
#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// Statistical tests accept |estimate - model| <= kSigmas * (standard error of
// the estimator): a false failure has probability ~6e-7 per check (normal tails).
constexpr double kSigmas = 5;
// Vignetting() against the closed form: both are a few flops in double.
constexpr double kVignettingTolerance = 1e-14;  // relative
// A float holds ~4000 DN to 2.4e-4 DN: the float exposure may round either way at .5.
constexpr double kFloatRounding_dn = 1e-3;
constexpr int kSide = 256;  // 65536 pixels: 0.4 % standard error on a variance

CameraIntrinsics Camera(int width = kSide, int height = kSide) {
  CameraIntrinsics c;
  c.width_px = width;
  c.height_px = height;
  c.fx = c.fy = 0.8 * width;
  c.cx = (width - 1) / 2.0 + 3.25;
  c.cy = (height - 1) / 2.0 - 1.5;
  return c;
}

SensorModel FlatSensor() {
  SensorModel s;
  s.bit_depth = 12;
  s.full_well_e = 20000;
  s.gain_e_per_dn = 2.5;
  s.read_noise_e = 3;
  s.black_level_dn = 64;
  s.responsivity = 100;
  s.natural_vignetting = false;
  return s;
}

struct NoiseCase {
  std::string name;
  double mean_e;  // electrons per pixel
};

class SensorNoiseTest : public ::testing::TestWithParam<NoiseCase> {};

// DN = round(e / g + b) with e = Poisson(mu) + N(0, rn^2): mean mu / g + b and
// variance (mu + rn^2) / g^2 + 1/12, the last term from rounding (Sheppard's
// correction, valid here as the noise spans several DN). Standard errors for N
// pixels: sigma / sqrt(N) for the mean, sigma^2 sqrt(2 / (N - 1)) for the
// sample variance (the excess kurtosis of Poisson, 1 / mu, adds < 0.5 %).
TEST_P(SensorNoiseTest, MeanAndVarianceMatchTheModel) {
  const CameraIntrinsics camera = Camera();
  const SensorModel sensor = FlatSensor();
  const double exposure_s = 0.01;
  const float radiance = static_cast<float>(GetParam().mean_e / (sensor.responsivity * exposure_s));
  const double mean_e = static_cast<double>(radiance) * sensor.responsivity * exposure_s;
  const std::vector<float> image(kSide * kSide, radiance);
  const std::vector<uint16_t> dn = ExposeToDn(image, kSide, kSide, camera, sensor, exposure_s, 42);
  double sum = 0, sum2 = 0;
  for (uint16_t v : dn) sum += v;
  const double n = static_cast<double>(dn.size());
  const double mean = sum / n;
  for (uint16_t v : dn) sum2 += (v - mean) * (v - mean);
  const double variance = sum2 / (n - 1);
  const double g = sensor.gain_e_per_dn;
  const double model_mean = mean_e / g + sensor.black_level_dn;
  const double model_variance = (mean_e + sensor.read_noise_e * sensor.read_noise_e) / (g * g) + 1.0 / 12;
  EXPECT_NEAR(mean, model_mean, kSigmas * std::sqrt(model_variance / n));
  EXPECT_NEAR(variance, model_variance, kSigmas * model_variance * std::sqrt(2 / (n - 1)));

  // DnToRadianceScale inverts the mean.
  const double scale = DnToRadianceScale(camera, sensor, exposure_s, 10, 20);
  EXPECT_NEAR((mean - sensor.black_level_dn) * scale, radiance,
              kSigmas * std::sqrt(model_variance / n) * scale);
}

INSTANTIATE_TEST_SUITE_P(Sensor, SensorNoiseTest,
                         ::testing::Values(NoiseCase{"LowLight20e", 20}, NoiseCase{"Poisson500e", 500},
                                           NoiseCase{"Gaussian4000e", 4000}, NoiseCase{"Gaussian9000e", 9000}),
                         [](const ::testing::TestParamInfo<NoiseCase>& param_info) { return param_info.param.name; });

TEST(SensorTest, FloatExposureHasTheSameNoiseWithoutQuantization) {
  const CameraIntrinsics camera = Camera();
  const SensorModel sensor = FlatSensor();
  const std::vector<float> image(kSide * kSide, 500.0f);  // 500 e at 0.01 s
  const std::vector<float> dn = ExposeToFloat(image, kSide, kSide, camera, sensor, 0.01, 42);
  const std::vector<uint16_t> quantized = ExposeToDn(image, kSide, kSide, camera, sensor, 0.01, 42);
  for (size_t i = 0; i < dn.size(); ++i) {
    // Same random numbers: the float is the DN before rounding, itself rounded to float.
    ASSERT_LE(std::abs(quantized[i] - static_cast<double>(dn[i])), 0.5 + kFloatRounding_dn) << i;
  }
}

TEST(SensorTest, SaturationClampsAtTheAdcMaximum) {
  const CameraIntrinsics camera = Camera(32, 32);
  SensorModel sensor = FlatSensor();
  const std::vector<float> bright(32 * 32, 1e6f);
  for (int bits : {8, 12, 16}) {
    sensor.bit_depth = bits;
    sensor.full_well_e = 1e6;  // the ADC saturates before the well
    for (uint16_t v : ExposeToDn(bright, 32, 32, camera, sensor, 1.0, 1)) {
      ASSERT_EQ(v, (1 << bits) - 1) << bits;
    }
  }
  // A well that fills before the ADC: every pixel reads full_well / gain + black.
  sensor.bit_depth = 12;
  sensor.full_well_e = 5000;
  for (uint16_t v : ExposeToDn(bright, 32, 32, camera, sensor, 1.0, 1)) ASSERT_EQ(v, 2000 + 64);
}

TEST(SensorTest, SameSeedSameBytesDifferentSeedDifferentBytes) {
  const CameraIntrinsics camera = Camera(64, 48);
  SensorModel sensor = FlatSensor();
  sensor.natural_vignetting = true;
  std::vector<float> image(64 * 48);
  for (size_t i = 0; i < image.size(); ++i) image[i] = static_cast<float>(i % 97) * 30.0f;
  const auto a = ExposeToDn(image, 64, 48, camera, sensor, 0.01, 5);
  const auto b = ExposeToDn(image, 64, 48, camera, sensor, 0.01, 5);
  const auto c = ExposeToDn(image, 64, 48, camera, sensor, 0.01, 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  int rows_equal = 0;  // each row has its own stream: no row repeats between seeds
  for (int y = 0; y < 48; ++y) {
    rows_equal += std::equal(a.begin() + y * 64, a.begin() + (y + 1) * 64, c.begin() + y * 64);
  }
  EXPECT_EQ(rows_equal, 0);
}

TEST(SensorTest, VignettingIsCos4OfTheFieldAngleTimesThePolynomial) {
  const CameraIntrinsics camera = Camera(640, 480);
  SensorModel sensor = FlatSensor();
  sensor.natural_vignetting = true;
  sensor.vignetting_v1 = -0.2;
  sensor.vignetting_v2 = 0.05;
  const double half_diagonal = 0.5 * std::hypot(640.0, 480.0);
  for (const Eigen::Vector2d& pixel : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(639.5, 479.5),
                                       Eigen::Vector2d(0, 479), Eigen::Vector2d(camera.cx, camera.cy)}) {
    // Field angle of the pinhole ray through the pixel (no distortion here).
    const double cos_theta = camera.Unproject(pixel).z();
    const double r2 = (pixel - Eigen::Vector2d(camera.cx, camera.cy)).squaredNorm() / (half_diagonal * half_diagonal);
    const double expected = std::pow(cos_theta, 4) * (1 - 0.2 * r2 + 0.05 * r2 * r2);
    EXPECT_NEAR(Vignetting(camera, sensor, pixel.x(), pixel.y()), expected, kVignettingTolerance * expected);
  }
  EXPECT_EQ(Vignetting(camera, sensor, camera.cx, camera.cy), 1.0);
  sensor.vignetting_v1 = -3;  // zero inside the image
  EXPECT_THROW(Vignetting(camera, sensor, -0.5, -0.5), Error);
}

TEST(SensorTest, RadianceRecoveredThroughVignetting) {
  const CameraIntrinsics camera = Camera();
  SensorModel sensor = FlatSensor();
  sensor.natural_vignetting = true;
  sensor.vignetting_v1 = -0.1;
  const double exposure_s = 0.02, radiance = 2000;  // 4000 e on axis
  const std::vector<float> image(kSide * kSide, static_cast<float>(radiance));
  const std::vector<uint16_t> dn = ExposeToDn(image, kSide, kSide, camera, sensor, exposure_s, 3);
  double sum = 0, sum2 = 0;
  for (int y = 0; y < kSide; ++y) {
    for (int x = 0; x < kSide; ++x) {
      const double l = (dn[static_cast<size_t>(y * kSide + x)] - sensor.black_level_dn) *
                       DnToRadianceScale(camera, sensor, exposure_s, x, y);
      sum += l;
      sum2 += l * l;
    }
  }
  const double n = kSide * kSide;
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, radiance, kSigmas * sd / std::sqrt(n));
}

TEST(SensorTest, PngSampleIsLeftJustified) {
  EXPECT_EQ(ToPngSample(4095, 12), 65520);
  EXPECT_EQ(ToPngSample(1, 12), 16);
  EXPECT_EQ(ToPngSample(255, 8), 65280);
  EXPECT_EQ(ToPngSample(65535, 16), 65535);
  for (int bits = 8; bits <= 16; ++bits) {
    for (int dn = 0; dn < (1 << bits); dn += 1 + (dn >> 6)) {
      ASSERT_EQ(FromPngSample(ToPngSample(static_cast<uint16_t>(dn), bits), bits), dn) << bits;
    }
  }
  EXPECT_THROW(ToPngSample(4096, 12), Error);
  EXPECT_THROW(ToPngSample(0, 7), Error);
}

TEST(SensorTest, ExposureBracket) {
  const std::vector<double> b = ExposureBracket(0.001, 4, 4);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_DOUBLE_EQ(b[0], 0.001);
  EXPECT_DOUBLE_EQ(b[3], 0.064);
  EXPECT_EQ(ExposureBracket(0.5, 1, 0).size(), 1u);
  EXPECT_THROW(ExposureBracket(0, 3, 2), Error);
  EXPECT_THROW(ExposureBracket(0.01, 3, 1), Error);
  EXPECT_THROW(ExposureBracket(0.01, 0, 2), Error);
}

TEST(SensorTest, BadInputsAreErrors) {
  const CameraIntrinsics camera = Camera(32, 32);
  const SensorModel sensor = FlatSensor();
  std::vector<float> image(32 * 32, 1.0f);
  EXPECT_THROW(ExposeToDn(image, 32, 16, camera, sensor, 0.01, 1), Error);
  EXPECT_THROW(ExposeToDn(image, 32, 32, camera, sensor, 0, 1), Error);
  image[5 * 32 + 7] = std::nanf("");
  try {
    ExposeToDn(image, 32, 32, camera, sensor, 0.01, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "radiance at pixel (7, 5)");
  }
}

// --- YAML ---

const char* kCameraYaml =
    "width_px: 640\nheight_px: 480\nfx: 500\nfy: 501\ncx: 319.5\ncy: 239.5\n"
    "distortion: [-0.1, 0.01, 0.001, -0.001, 0.002]\n";
const char* kSensorYaml =
    "pixel_pitch_um: 3.45\nbit_depth: 12\nfull_well_e: 10000\ngain_e_per_dn: 2.5\nread_noise_e: 2\n"
    "black_level_dn: 64\nresponsivity: 120\nnatural_vignetting: false\nvignetting_v1: -0.1\n";

TEST(SensorYamlTest, ParsesAndRoundTrips) {
  const io::YamlMap m = io::YamlMap::LoadString(kCameraYaml, "camera.yaml");
  const CameraIntrinsics c = ParseCameraIntrinsics(m);
  m.CheckAllKeysUsed();
  EXPECT_EQ(c.width_px, 640);
  EXPECT_EQ(c.fy, 501);
  EXPECT_EQ(c.distortion[4], 0.002);
  EXPECT_EQ(c.distortion[5], 0);
  CameraIntrinsics odd = c;
  odd.fx = 1.0 / 3;
  odd.distortion[11] = 1e-7 / 3;
  const CameraIntrinsics back =
      ParseCameraIntrinsics(io::YamlMap::LoadString(CameraIntrinsicsYaml(odd), "written.yaml"));
  EXPECT_EQ(back.fx, odd.fx);
  EXPECT_EQ(back.distortion, odd.distortion);
  EXPECT_EQ(back.cy, odd.cy);

  const io::YamlMap sm = io::YamlMap::LoadString(kSensorYaml, "sensor.yaml");
  SensorModel s = ParseSensorModel(sm);
  sm.CheckAllKeysUsed();
  EXPECT_EQ(s.bit_depth, 12);
  EXPECT_FALSE(s.natural_vignetting);
  EXPECT_EQ(s.vignetting_v2, 0);
  s.responsivity = 0.1;
  const SensorModel s2 = ParseSensorModel(io::YamlMap::LoadString(SensorModelYaml(s), "written.yaml"));
  EXPECT_EQ(s2.responsivity, s.responsivity);
  EXPECT_EQ(s2.vignetting_v1, s.vignetting_v1);
  EXPECT_EQ(s2.natural_vignetting, s.natural_vignetting);
}

struct BadYamlCase {
  std::string name;
  std::string replace;  // a whole line "key: value" of the good text
  std::string field;    // the field the error must name
};

std::string Replace(const std::string& text, const std::string& line) {
  const std::string key = line.substr(0, line.find(':') + 1);
  std::string out;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    const std::string current = text.substr(start, end - start);
    out += (current.rfind(key, 0) == 0 ? line : current) + "\n";
    start = end + 1;
  }
  return out;
}

class BadCameraYamlTest : public ::testing::TestWithParam<BadYamlCase> {};

TEST_P(BadCameraYamlTest, NamesTheField) {
  const std::string text = Replace(kCameraYaml, GetParam().replace);
  try {
    ParseCameraIntrinsics(io::YamlMap::LoadString(text, "camera.yaml"));
    FAIL() << "accepted:\n" << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, GetParam().field) << e.what();
    EXPECT_EQ(e.info().file, "camera.yaml");
    EXPECT_GT(e.info().line, 0) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Camera, BadCameraYamlTest,
    ::testing::Values(BadYamlCase{"ZeroFx", "fx: 0", "fx"}, BadYamlCase{"NegativeFy", "fy: -3", "fy"},
                      BadYamlCase{"NanFx", "fx: .nan", "fx"}, BadYamlCase{"CxOutside", "cx: 700", "cx"},
                      BadYamlCase{"CyOutside", "cy: -1", "cy"}, BadYamlCase{"TinyWidth", "width_px: 8", "width_px"},
                      BadYamlCase{"HugeHeight", "height_px: 20000", "height_px"},
                      BadYamlCase{"FractionalWidth", "width_px: 640.5", "width_px"},
                      BadYamlCase{"SixCoefficients", "distortion: [0, 0, 0, 0, 0, 0]", "distortion"},
                      BadYamlCase{"InfCoefficient", "distortion: [0, .inf, 0, 0]", "distortion[1]"},
                      BadYamlCase{"FoldsOver", "distortion: [-0.9, 0, 0, 0]", "distortion"}),
    [](const ::testing::TestParamInfo<BadYamlCase>& param_info) { return param_info.param.name; });

class BadSensorYamlTest : public ::testing::TestWithParam<BadYamlCase> {};

TEST_P(BadSensorYamlTest, NamesTheField) {
  const std::string text = Replace(kSensorYaml, GetParam().replace);
  try {
    ParseSensorModel(io::YamlMap::LoadString(text, "sensor.yaml"));
    FAIL() << "accepted:\n" << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, GetParam().field) << e.what();
    EXPECT_GT(e.info().line, 0) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sensor, BadSensorYamlTest,
    ::testing::Values(BadYamlCase{"BitDepth20", "bit_depth: 20", "bit_depth"},
                      BadYamlCase{"BitDepth4", "bit_depth: 4", "bit_depth"},
                      BadYamlCase{"ZeroGain", "gain_e_per_dn: 0", "gain_e_per_dn"},
                      BadYamlCase{"NegativeReadNoise", "read_noise_e: -1", "read_noise_e"},
                      BadYamlCase{"InfResponsivity", "responsivity: .inf", "responsivity"},
                      BadYamlCase{"BlackAboveRange", "black_level_dn: 5000", "black_level_dn"},
                      BadYamlCase{"ZeroPitch", "pixel_pitch_um: 0", "pixel_pitch_um"},
                      BadYamlCase{"VignettingNotBool", "natural_vignetting: maybe", "natural_vignetting"},
                      BadYamlCase{"NegativeWell", "full_well_e: -5", "full_well_e"}),
    [](const ::testing::TestParamInfo<BadYamlCase>& param_info) { return param_info.param.name; });

}  // namespace
}  // namespace nfp::acquisition

namespace nfp::acquisition {
namespace {

// The simulator's defects (sensor_defects.h) have the statistics their keys
// state, over 65536 pixels (same kSigmas rule as above).
TEST(SensorDefects, MapsAndDarkFramesHaveTheStatedStatistics) {
  const CameraIntrinsics camera = Camera();
  const SensorModel sensor = FlatSensor();
  SensorDefects d;
  d.dark_current_e_per_s = 5000;
  d.dark_current_fpn_rel = 0.2;  // clamped at 0 only 5 sigma down: no visible bias
  d.offset_fpn_dn = 4;
  d.prnu_rel = 0.01;
  const DefectMaps maps = DrawDefectMaps(d, camera, 7);
  const double n = double(maps.response.size());
  auto mean_sd = [n](const std::vector<float>& v) {
    double s = 0, s2 = 0;
    for (float x : v) s += x;
    const double m = s / n;
    for (float x : v) s2 += (x - m) * (x - m);
    return std::pair{m, std::sqrt(s2 / (n - 1))};
  };
  const auto [dark_mean, dark_sd] = mean_sd(maps.dark_e_per_s);
  EXPECT_NEAR(dark_mean, 5000, kSigmas * 1000 / std::sqrt(n));
  EXPECT_NEAR(dark_sd, 1000, kSigmas * 1000 / std::sqrt(2 * n));
  const auto [offset_mean, offset_sd] = mean_sd(maps.offset_dn);
  EXPECT_NEAR(offset_mean, 0, kSigmas * 4 / std::sqrt(n));
  EXPECT_NEAR(offset_sd, 4, kSigmas * 4 / std::sqrt(2 * n));
  const auto [response_mean, response_sd] = mean_sd(maps.response);
  EXPECT_NEAR(response_mean, 1, kSigmas * 0.01 / std::sqrt(n));
  EXPECT_NEAR(response_sd, 0.01, kSigmas * 0.01 / std::sqrt(2 * n));
  // The same seed, the same camera.
  EXPECT_EQ(DrawDefectMaps(d, camera, 7).offset_dn, maps.offset_dn);
  // A dark frame: black + dark current x t / gain on average (offsets average to 0).
  const std::vector<float> black(maps.response.size(), 0.0f);
  const double t = 0.02;
  const std::vector<float> dn = ExposeToFloatWithDefects(black, camera, sensor, d, maps, t, 11);
  double sum = 0;
  for (float x : dn) sum += x;
  const double expected = sensor.black_level_dn + 5000 * t / sensor.gain_e_per_dn;
  // Per pixel: shot noise of 100 e, the dark FPN (20 e), the offset FPN (4 DN), read noise.
  const double sd_dn = std::sqrt((100 + 400 + 9) / 6.25 + 16.0);
  EXPECT_NEAR(sum / n, expected, kSigmas * sd_dn / std::sqrt(n));
}

TEST(SensorDefects, TheResponseCompressesAsStated) {
  SensorDefects d;
  const SensorModel sensor = FlatSensor();
  EXPECT_EQ(RawFromLinearDn(d, sensor, 1234.5), 1234.5);  // no non-linearity: the identity
  d.nonlinearity = 0.1;
  EXPECT_EQ(RawFromLinearDn(d, sensor, 0), 0);
  EXPECT_NEAR(RawFromLinearDn(d, sensor, 4095), 4095 * 0.9, 1e-9);
}

}  // namespace
}  // namespace nfp::acquisition
