// The simulated image sensor: how radiance at the lens becomes digital numbers.
//
// A pixel collects electrons = radiance * vignetting * responsivity * exposure;
// shot noise (Poisson) and read noise (Gaussian) are added, the well clips at
// full_well_e, and the ADC gives DN = electrons / gain + black level, rounded and
// clamped to [0, 2^bit_depth - 1]. The float path (EXR) is the same without the
// rounding and the ADC clamp. Vignetting is the natural cos^4 law of the
// image-side field angle times a radial polynomial. Also here: how a
// bit_depth-bit value is stored in a 16-bit PNG, exposure brackets, the inverse
// scale from DN back to radiance, and the YAML reader and writer for camera
// intrinsics and the sensor.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {

struct SensorModel {
  double pixel_pitch_um = 3.45;   // pixel pitch, micrometres
  int bit_depth = 12;             // ADC bits, 8..16
  double full_well_e = 10000;     // well capacity, electrons
  double gain_e_per_dn = 2.5;     // electrons per DN
  double read_noise_e = 2.5;      // read noise standard deviation, electrons
  double black_level_dn = 64;     // offset added by the ADC, DN
  // Electrons per second per unit radiance (cd/m^2 for the luminance channel)
  // at the pixel, on axis, with f-number, pixel area, transmission and QE folded in.
  double responsivity = 100;
  // Vignetting: cos^4(theta') (when natural_vignetting) times
  // 1 + vignetting_v1 r^2 + vignetting_v2 r^4; see Vignetting().
  bool natural_vignetting = true;
  double vignetting_v1 = 0;
  double vignetting_v2 = 0;
};

// How an exposure is written: 16-bit PNG of DN, or float EXR (see ExposeToFloat).
enum class PixelFormat { kPng16, kExrFloat };

// Above this mean (electrons) shot noise is drawn from N(mean, mean) instead of
// Poisson(mean): the relative error of the approximation in variance is zero
// and in skewness 1/sqrt(mean) < 3 %, far below what 12-bit quantization shows,
// and std::poisson_distribution gets slow and loses precision for huge means.
inline constexpr double kPoissonGaussianThreshold_e = 1000;

// Relative illumination at pixel (x_px, y_px) (OpenCV pixel-centre convention).
// theta' is the image-side field angle, tan(theta') = |((x - cx) / fx, (y - cy) / fy)|
// (the distorted normalised point: the cos^4 law applies where the light lands).
// r is the normalised image radius: the distance from (cx, cy) divided by half
// the image diagonal, hypot(width_px, height_px) / 2, so r is about 1 at the
// corners. Returns cos^4(theta') (1 if natural_vignetting is off) times
// 1 + v1 r^2 + v2 r^4. Dimensionless; may exceed 1 if v1, v2 > 0. Throws
// nfp::Error if the value is not positive (a polynomial with a root in the image).
double Vignetting(const CameraIntrinsics& camera, const SensorModel& sensor, double x_px, double y_px);

// Exposes a one-channel radiance image (row-major, width * height values, in
// the unit responsivity is per, usually cd/m^2) for exposure_s seconds and
// returns DN in [0, 2^bit_depth - 1], row-major. Throws nfp::Error if the sizes
// disagree with each other or with the camera, if exposure_s is not positive
// and finite, or if a radiance is negative or non-finite (naming the pixel).
//
// Random numbers: row y draws from its own std::mt19937_64 seeded with
// SplitMix64(seed + (y + 1) * 0x9E3779B97F4A7C15), pixels left to right, so rows
// can be exposed in any order or in parallel and give the same bytes. (The
// standard library's distributions are implementation-defined: bytes repeat for
// a seed with the same standard library, not across libstdc++ and libc++.)
std::vector<uint16_t> ExposeToDn(std::span<const float> radiance, int width, int height,
                                 const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s,
                                 uint64_t seed);

// As ExposeToDn with the same random numbers, for float (EXR) output: DN as a
// real number, electrons / gain + black_level_dn with electrons clipped to
// [-inf, full_well_e], neither rounded nor clamped to the ADC range.
std::vector<float> ExposeToFloat(std::span<const float> radiance, int width, int height,
                                 const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s,
                                 uint64_t seed);

// A DN of bit_depth bits stored in a 16-bit PNG sample, left-justified as many
// cameras write it: dn << (16 - bit_depth). The manifest records bit_depth and
// the shift. Throws nfp::Error if bit_depth is outside [8, 16] or dn does not fit.
uint16_t ToPngSample(uint16_t dn, int bit_depth);
// Inverse of ToPngSample: sample >> (16 - bit_depth) (low bits, if any, dropped).
uint16_t FromPngSample(uint16_t sample, int bit_depth);

// Exposure times (seconds) of a bracket: base_s * ratio^i for i = 0 .. count - 1,
// ascending when ratio > 1. Throws nfp::Error unless base_s > 0, count in
// [1, 32] and ratio > 1 (ratio is ignored when count is 1).
std::vector<double> ExposureBracket(double base_s, int count, double ratio);

// Radiance per DN above black at pixel (x_px, y_px) for an exposure of
// exposure_s seconds: gain_e_per_dn / (responsivity * exposure_s * Vignetting()).
// So for an unsaturated pixel, mean(DN - black_level_dn) * DnToRadianceScale(...)
// is the radiance (in the unit responsivity is per), the noise averaging out.
// Throws nfp::Error if exposure_s is not positive and finite, or as Vignetting().
double DnToRadianceScale(const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s,
                         double x_px, double y_px);

// Reads camera intrinsics from a mapping with keys width_px, height_px (each in
// [16, 16384]), fx, fy (pixels, positive), cx, cy (pixels, inside the image:
// [-0.5, width - 0.5] by the pixel-centre convention) and optional distortion
// (a list of 4, 5, 8 or 12 numbers in OpenCV order; missing trailing ones are
// zero; absent: no distortion). The lens must be invertible at the image's
// corners and edge midpoints. Throws nfp::Error naming file, line and field.
// Does not call CheckAllKeysUsed (the caller owns the whole file).
CameraIntrinsics ParseCameraIntrinsics(const io::YamlMap& m);

// Reads a SensorModel from a mapping with keys pixel_pitch_um (> 0), bit_depth
// ([8, 16]), full_well_e (> 0), gain_e_per_dn (> 0), read_noise_e (>= 0),
// black_level_dn ([0, 2^bit_depth - 1)), responsivity (> 0) and optional
// natural_vignetting (default true), vignetting_v1, vignetting_v2 (default 0).
// Throws nfp::Error naming file, line and field. Does not call CheckAllKeysUsed.
SensorModel ParseSensorModel(const io::YamlMap& m);

// Writes the keys ParseCameraIntrinsics / ParseSensorModel read, as entries of
// the mapping `out` is in (the caller opens and closes the map), doubles in
// their shortest form that reads back exactly (io::Shortest). Distortion is written with
// all 12 coefficients.
void EmitCameraIntrinsics(YAML::Emitter& out, const CameraIntrinsics& camera);
void EmitSensorModel(YAML::Emitter& out, const SensorModel& sensor);
// The same, as a standalone YAML document with one top-level mapping.
std::string CameraIntrinsicsYaml(const CameraIntrinsics& camera);
std::string SensorModelYaml(const SensorModel& sensor);

}  // namespace nfp::acquisition
