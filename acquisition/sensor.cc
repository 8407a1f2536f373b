#include "nfp/acquisition/sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

constexpr int kMinBitDepth = 8;
constexpr int kMaxBitDepth = 16;
constexpr int kMinImageSide_px = 16;
constexpr int kMaxImageSide_px = 16384;
constexpr int kMaxBracketCount = 32;
constexpr uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ull;  // SplitMix64's increment

uint64_t SplitMix64(uint64_t z) {
  z += kGoldenGamma;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void CheckBitDepth(int bit_depth) {
  if (bit_depth < kMinBitDepth || bit_depth > kMaxBitDepth) {
    throw Error({.field = "bit_depth", .value = std::to_string(bit_depth), .rule = "must be in [8, 16]"});
  }
}

// Electrons read out for each pixel (noise added, well clipped), row by row
// with the seeding scheme stated in sensor.h; `store(index, electrons)` keeps them.
template <typename Store>
void Expose(std::span<const float> radiance, int width, int height, const CameraIntrinsics& camera,
            const SensorModel& sensor, double exposure_s, uint64_t seed, Store store) {
  if (width != camera.width_px || height != camera.height_px) {
    throw Error({.field = "radiance image",
                 .value = std::to_string(width) + " x " + std::to_string(height),
                 .rule = "must match the camera, " + std::to_string(camera.width_px) + " x " +
                         std::to_string(camera.height_px)});
  }
  if (radiance.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw Error({.field = "radiance image",
                 .value = std::to_string(radiance.size()) + " values",
                 .rule = "must hold width * height values"});
  }
  if (!(exposure_s > 0) || !std::isfinite(exposure_s)) {
    throw Error({.field = "exposure_s", .value = std::to_string(exposure_s), .rule = "must be positive and finite"});
  }
  const double gain_per_radiance = sensor.responsivity * exposure_s;
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  for (int y = 0; y < height; ++y) {
    std::mt19937_64 rng(SplitMix64(seed + static_cast<uint64_t>(y + 1) * kGoldenGamma));
    for (int x = 0; x < width; ++x) {
      const size_t index = static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x);
      const double l = radiance[index];
      if (!(l >= 0) || !std::isfinite(l)) {
        throw Error({.field = "radiance at pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")",
                     .value = std::to_string(l),
                     .rule = "must be finite and not negative"});
      }
      const double mean_e = l * Vignetting(camera, sensor, x, y) * gain_per_radiance;
      double signal_e = 0;
      if (mean_e >= kPoissonGaussianThreshold_e) {
        signal_e = mean_e + std::sqrt(mean_e) * unit_normal(rng);
      } else if (mean_e > 0) {
        std::poisson_distribution<int64_t> poisson(mean_e);
        signal_e = static_cast<double>(poisson(rng));
      }
      const double read_e = sensor.read_noise_e * unit_normal(rng);
      store(index, std::min(signal_e + read_e, sensor.full_well_e));
    }
  }
}

void EmitDouble(YAML::Emitter& out, const char* key, double value) {
  out << YAML::Key << key << YAML::Value << io::Shortest{value};
}

}  // namespace

double Vignetting(const CameraIntrinsics& camera, const SensorModel& sensor, double x_px, double y_px) {
  const double dx = x_px - camera.cx, dy = y_px - camera.cy;
  double v = 1;
  if (sensor.natural_vignetting) {
    const double tan2 = (dx / camera.fx) * (dx / camera.fx) + (dy / camera.fy) * (dy / camera.fy);
    const double cos2 = 1 / (1 + tan2);
    v = cos2 * cos2;
  }
  const double half_diagonal = 0.5 * std::hypot(camera.width_px, camera.height_px);
  const double r2 = (dx * dx + dy * dy) / (half_diagonal * half_diagonal);
  v *= 1 + r2 * (sensor.vignetting_v1 + r2 * sensor.vignetting_v2);
  if (!(v > 0)) {
    throw Error({.field = "vignetting_v1, vignetting_v2",
                 .value = std::to_string(sensor.vignetting_v1) + ", " + std::to_string(sensor.vignetting_v2),
                 .rule = "vignetting must stay positive; it is " + std::to_string(v) + " at pixel (" +
                         std::to_string(x_px) + ", " + std::to_string(y_px) + ")"});
  }
  return v;
}

std::vector<uint16_t> ExposeToDn(std::span<const float> radiance, int width, int height,
                                 const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s,
                                 uint64_t seed) {
  CheckBitDepth(sensor.bit_depth);
  const double max_dn = std::ldexp(1.0, sensor.bit_depth) - 1;
  std::vector<uint16_t> dn(radiance.size());
  Expose(radiance, width, height, camera, sensor, exposure_s, seed, [&](size_t i, double electrons) {
    const double value = std::round(electrons / sensor.gain_e_per_dn + sensor.black_level_dn);
    dn[i] = static_cast<uint16_t>(std::clamp(value, 0.0, max_dn));
  });
  return dn;
}

std::vector<float> ExposeToFloat(std::span<const float> radiance, int width, int height,
                                 const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s,
                                 uint64_t seed) {
  std::vector<float> dn(radiance.size());
  Expose(radiance, width, height, camera, sensor, exposure_s, seed, [&](size_t i, double electrons) {
    dn[i] = static_cast<float>(electrons / sensor.gain_e_per_dn + sensor.black_level_dn);
  });
  return dn;
}

uint16_t ToPngSample(uint16_t dn, int bit_depth) {
  CheckBitDepth(bit_depth);
  if (dn >> bit_depth) {
    throw Error({.field = "dn", .value = std::to_string(dn),
                 .rule = "does not fit in " + std::to_string(bit_depth) + " bits"});
  }
  return static_cast<uint16_t>(dn << (16 - bit_depth));
}

uint16_t FromPngSample(uint16_t sample, int bit_depth) {
  CheckBitDepth(bit_depth);
  return static_cast<uint16_t>(sample >> (16 - bit_depth));
}

std::vector<double> ExposureBracket(double base_s, int count, double ratio) {
  if (!(base_s > 0) || !std::isfinite(base_s)) {
    throw Error({.field = "exposure base_s", .value = std::to_string(base_s), .rule = "must be positive and finite"});
  }
  if (count < 1 || count > kMaxBracketCount) {
    throw Error({.field = "exposure count", .value = std::to_string(count), .rule = "must be in [1, 32]"});
  }
  if (count > 1 && (!(ratio > 1) || !std::isfinite(ratio))) {
    throw Error({.field = "exposure ratio", .value = std::to_string(ratio), .rule = "must be finite and > 1"});
  }
  std::vector<double> times;
  for (int i = 0; i < count; ++i) times.push_back(base_s * std::pow(ratio, i));
  if (!std::isfinite(times.back())) {
    throw Error({.field = "exposure ratio", .value = std::to_string(ratio), .rule = "overflows the bracket"});
  }
  return times;
}

double DnToRadianceScale(const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s,
                         double x_px, double y_px) {
  if (!(exposure_s > 0) || !std::isfinite(exposure_s)) {
    throw Error({.field = "exposure_s", .value = std::to_string(exposure_s), .rule = "must be positive and finite"});
  }
  return sensor.gain_e_per_dn / (sensor.responsivity * exposure_s * Vignetting(camera, sensor, x_px, y_px));
}

CameraIntrinsics ParseCameraIntrinsics(const io::YamlMap& m) {
  constexpr double kMax = std::numeric_limits<double>::max();
  CameraIntrinsics c;
  c.width_px = m.Integer("width_px", kMinImageSide_px, kMaxImageSide_px);
  c.height_px = m.Integer("height_px", kMinImageSide_px, kMaxImageSide_px);
  c.fx = m.Number("fx", 0, kMax);
  if (!(c.fx > 0)) m.Fail("fx", "must be positive");
  c.fy = m.Number("fy", 0, kMax);
  if (!(c.fy > 0)) m.Fail("fy", "must be positive");
  c.cx = m.Number("cx", -0.5, c.width_px - 0.5);
  c.cy = m.Number("cy", -0.5, c.height_px - 0.5);
  if (m.Has("distortion")) {
    const std::vector<double> d = m.Numbers("distortion");
    if (d.size() != 4 && d.size() != 5 && d.size() != 8 && d.size() != 12) {
      m.Fail("distortion", "must have 4, 5, 8 or 12 coefficients (OpenCV order), not " + std::to_string(d.size()));
    }
    std::copy(d.begin(), d.end(), c.distortion.begin());
  }
  // A lens model must be invertible over the whole image.
  try {
    c.CheckInvertibleOverImage();
  } catch (const Error& e) {
    m.Fail(m.Has("distortion") ? "distortion" : "fx", "cannot be inverted over the image: " + e.info().value);
  }
  return c;
}

SensorModel ParseSensorModel(const io::YamlMap& m) {
  constexpr double kMax = std::numeric_limits<double>::max();
  SensorModel s;
  auto positive = [&](const char* key) {
    const double v = m.Number(key, 0, kMax);
    if (!(v > 0)) m.Fail(key, "must be positive");
    return v;
  };
  s.pixel_pitch_um = positive("pixel_pitch_um");
  s.bit_depth = m.Integer("bit_depth", kMinBitDepth, kMaxBitDepth);
  s.full_well_e = positive("full_well_e");
  s.gain_e_per_dn = positive("gain_e_per_dn");
  s.read_noise_e = m.Number("read_noise_e", 0, kMax);
  s.black_level_dn = m.Number("black_level_dn", 0, std::ldexp(1.0, s.bit_depth) - 2);
  s.responsivity = positive("responsivity");
  s.natural_vignetting = m.Bool("natural_vignetting", true);
  s.vignetting_v1 = m.Number("vignetting_v1", 0.0, -kMax, kMax);
  s.vignetting_v2 = m.Number("vignetting_v2", 0.0, -kMax, kMax);
  return s;
}

void EmitCameraIntrinsics(YAML::Emitter& out, const CameraIntrinsics& camera) {
  out << YAML::Key << "width_px" << YAML::Value << camera.width_px;
  out << YAML::Key << "height_px" << YAML::Value << camera.height_px;
  EmitDouble(out, "fx", camera.fx);
  EmitDouble(out, "fy", camera.fy);
  EmitDouble(out, "cx", camera.cx);
  EmitDouble(out, "cy", camera.cy);
  out << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double d : camera.distortion) out << io::Shortest{d};
  out << YAML::EndSeq;
}

void EmitSensorModel(YAML::Emitter& out, const SensorModel& sensor) {
  EmitDouble(out, "pixel_pitch_um", sensor.pixel_pitch_um);
  out << YAML::Key << "bit_depth" << YAML::Value << sensor.bit_depth;
  EmitDouble(out, "full_well_e", sensor.full_well_e);
  EmitDouble(out, "gain_e_per_dn", sensor.gain_e_per_dn);
  EmitDouble(out, "read_noise_e", sensor.read_noise_e);
  EmitDouble(out, "black_level_dn", sensor.black_level_dn);
  EmitDouble(out, "responsivity", sensor.responsivity);
  out << YAML::Key << "natural_vignetting" << YAML::Value << sensor.natural_vignetting;
  EmitDouble(out, "vignetting_v1", sensor.vignetting_v1);
  EmitDouble(out, "vignetting_v2", sensor.vignetting_v2);
}

std::string CameraIntrinsicsYaml(const CameraIntrinsics& camera) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  EmitCameraIntrinsics(out, camera);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string SensorModelYaml(const SensorModel& sensor) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  EmitSensorModel(out, sensor);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace nfp::acquisition
