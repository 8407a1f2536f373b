#include "nfp/acquisition/sensor_defects.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "nfp/acquisition/tracer.h"
#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// Streams of Rng for the defect maps (apart from the simulator's own).
enum : uint64_t { kStreamOffset = 1, kStreamDark = 2, kStreamPrnu = 3, kStreamDust = 4 };

// Box-Muller on the portable Rng: the same maps with every standard library.
double Normal(Rng& rng) {
  const double u1 = 1.0 - rng.Uniform(), u2 = rng.Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double TopCode(const SensorModel& sensor) { return std::ldexp(1.0, sensor.bit_depth) - 1.0; }

}  // namespace

bool SensorDefects::any() const {
  return dark_current_e_per_s != 0 || offset_fpn_dn != 0 || prnu_rel != 0 || vignetting_v1 != 0 ||
         dust_count != 0 || nonlinearity != 0 || responsivity_error_rel != 0;
}

bool CalibrationFrameSpec::any() const {
  return darks_per_exposure > 0 || flat_luminance_cd_m2 > 0 || reference_luminance_cd_m2 > 0 || response_curve ||
         responsivity_uncertainty_rel > 0;
}

SensorDefects ParseSensorDefects(const io::YamlMap& m) {
  SensorDefects d;
  d.dark_current_e_per_s = m.Number("dark_current_e_per_s", 0, 0, 1e7);
  d.dark_current_fpn_rel = m.Number("dark_current_fpn_rel", 0, 0, 10);
  d.offset_fpn_dn = m.Number("offset_fpn_dn", 0, 0, 1000);
  d.prnu_rel = m.Number("prnu_rel", 0, 0, 0.2);
  d.vignetting_v1 = m.Number("vignetting_v1", 0, -0.9, 1);
  if (m.Has("dust")) {
    const io::YamlMap dust = m.Map("dust");
    d.dust_count = dust.Integer("count", 0, 10000);
    d.dust_radius_px = dust.Number("radius_px", 0.5, 1000);
    d.dust_depth = dust.Number("depth", 0, 0.9);
    dust.CheckAllKeysUsed();
  }
  // The response must stay increasing up to 1.25 x the top code (float
  // frames exceed it), where its slope is 1 - 2.5 a: a < 0.4; 0.3 keeps a margin.
  d.nonlinearity = m.Number("nonlinearity", 0, 0, 0.3);
  d.responsivity_error_rel = m.Number("responsivity_error_rel", 0, -0.5, 0.5);
  m.CheckAllKeysUsed();
  return d;
}

CalibrationFrameSpec ParseCalibrationFrameSpec(const io::YamlMap& m) {
  CalibrationFrameSpec c;
  c.darks_per_exposure = m.Integer("darks_per_exposure", 0, 0, 256);
  if (m.Has("dark_exposures_s")) {
    c.dark_exposures_s = m.Numbers("dark_exposures_s");
    if (c.dark_exposures_s.empty() || c.dark_exposures_s.size() > 32) m.Fail("dark_exposures_s", "needs 1 to 32 exposures");
    for (double t : c.dark_exposures_s) {
      if (!(t >= 1e-9 && t <= 3600)) m.Fail("dark_exposures_s", "each must be in [1e-9, 3600] s");
    }
  }
  if (m.Has("flat")) {
    const io::YamlMap f = m.Map("flat");
    c.flat_luminance_cd_m2 = f.Number("luminance_cd_m2", 1e-9, 1e9);
    c.flat_exposure_s = f.Number("exposure_s", 1e-9, 3600);
    c.flat_frames_averaged = f.Integer("frames_averaged", 1, 1, 256);
    f.CheckAllKeysUsed();
  }
  if (m.Has("reference")) {
    const io::YamlMap r = m.Map("reference");
    c.reference_luminance_cd_m2 = r.Number("luminance_cd_m2", 1e-9, 1e9);
    c.reference_uncertainty_rel = r.Number("uncertainty_rel", 0, 1);
    c.reference_exposure_s = r.Number("exposure_s", 1e-9, 3600);
    c.reference_size_px = r.Integer("size_px", 16, 1, 16384);
    r.CheckAllKeysUsed();
  }
  c.response_curve = m.Bool("response_curve", false);
  c.responsivity_uncertainty_rel = m.Number("responsivity_uncertainty_rel", 0, 0, 1);
  m.CheckAllKeysUsed();
  return c;
}

DefectMaps DrawDefectMaps(const SensorDefects& d, const CameraIntrinsics& camera, uint64_t seed) {
  DefectMaps maps;
  maps.width = camera.width_px;
  maps.height = camera.height_px;
  const size_t n = static_cast<size_t>(maps.width) * maps.height;
  maps.response.assign(n, 1.0f);
  maps.offset_dn.assign(n, 0.0f);
  maps.dark_e_per_s.assign(n, 0.0f);
  Rng offset_rng(seed, kStreamOffset, 0), dark_rng(seed, kStreamDark, 0), prnu_rng(seed, kStreamPrnu, 0);
  Rng dust_rng(seed, kStreamDust, 0);
  std::vector<double> dust_x(d.dust_count), dust_y(d.dust_count);
  for (int k = 0; k < d.dust_count; ++k) {
    dust_x[k] = dust_rng.Uniform() * maps.width;
    dust_y[k] = dust_rng.Uniform() * maps.height;
  }
  const double half_diagonal = 0.5 * std::hypot(camera.width_px, camera.height_px);
  for (int y = 0; y < maps.height; ++y) {
    for (int x = 0; x < maps.width; ++x) {
      const size_t i = static_cast<size_t>(y) * maps.width + x;
      const double dx = x - camera.cx, dy = y - camera.cy;
      double response = (1 + d.vignetting_v1 * (dx * dx + dy * dy) / (half_diagonal * half_diagonal)) *
                        (1 + d.prnu_rel * Normal(prnu_rng)) * (1 + d.responsivity_error_rel);
      for (int k = 0; k < d.dust_count; ++k) {
        const double r2 = (x - dust_x[k]) * (x - dust_x[k]) + (y - dust_y[k]) * (y - dust_y[k]);
        response *= 1 - d.dust_depth * std::exp(-r2 / (2 * d.dust_radius_px * d.dust_radius_px));
      }
      maps.response[i] = static_cast<float>(std::max(response, 0.0));
      maps.offset_dn[i] = static_cast<float>(d.offset_fpn_dn * Normal(offset_rng));
      maps.dark_e_per_s[i] =
          static_cast<float>(std::max(0.0, d.dark_current_e_per_s * (1 + d.dark_current_fpn_rel * Normal(dark_rng))));
    }
  }
  return maps;
}

double RawFromLinearDn(const SensorDefects& d, const SensorModel& sensor, double linear_dn) {
  return linear_dn * (1 - d.nonlinearity * linear_dn / TopCode(sensor));
}

std::vector<float> ExposeToFloatWithDefects(std::span<const float> radiance, const CameraIntrinsics& camera,
                                            const SensorModel& sensor, const SensorDefects& defects,
                                            const DefectMaps& maps, double exposure_s, uint64_t seed) {
  NFP_CHECK_EQ(radiance.size(), maps.response.size());
  // Dark current as the radiance that gives its electrons: the tracer-free
  // exposure then draws shot noise on signal and dark current together.
  std::vector<float> equivalent(radiance.size());
  for (int y = 0; y < maps.height; ++y) {
    for (int x = 0; x < maps.width; ++x) {
      const size_t i = static_cast<size_t>(y) * maps.width + x;
      const double dark = maps.dark_e_per_s[i] / (sensor.responsivity * Vignetting(camera, sensor, x, y));
      equivalent[i] = static_cast<float>(radiance[i] * maps.response[i] + dark);
    }
  }
  std::vector<float> dn = ExposeToFloat(equivalent, maps.width, maps.height, camera, sensor, exposure_s, seed);
  for (size_t i = 0; i < dn.size(); ++i) {
    dn[i] = static_cast<float>(RawFromLinearDn(defects, sensor, dn[i] + maps.offset_dn[i]));
  }
  return dn;
}

std::vector<uint16_t> ExposeToDnWithDefects(std::span<const float> radiance, const CameraIntrinsics& camera,
                                            const SensorModel& sensor, const SensorDefects& defects,
                                            const DefectMaps& maps, double exposure_s, uint64_t seed) {
  const std::vector<float> dn = ExposeToFloatWithDefects(radiance, camera, sensor, defects, maps, exposure_s, seed);
  std::vector<uint16_t> out(dn.size());
  const double top = TopCode(sensor);
  for (size_t i = 0; i < dn.size(); ++i) out[i] = static_cast<uint16_t>(std::clamp(std::round(double(dn[i])), 0.0, top));
  return out;
}

}  // namespace nfp::acquisition
