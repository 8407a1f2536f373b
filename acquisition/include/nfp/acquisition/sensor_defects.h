// What a real camera does that the capture's sensor section does not state,
// for the simulator to produce and the photometric calibration
// (resample/camera_response.h) to remove, so each correction is tested
// against truth. Rig file sections (all keys optional, absent = no defect):
//
//   defects:
//     dark_current_e_per_s   mean dark current, electrons per second
//     dark_current_fpn_rel   its pixel-to-pixel spread (relative sigma; a
//                            pixel's rate is clamped at 0)
//     offset_fpn_dn          per-pixel offset above black_level_dn, sigma (DN)
//     prnu_rel               pixel response non-uniformity, relative sigma
//     vignetting_v1          unstated relative illumination 1 + v1 r^2 (r as
//                            sensor.h's Vignetting), on top of the stated one
//     dust: {count, radius_px, depth}   Gaussian shadows of dust on the
//                            sensor window: 1 - depth exp(-d^2 / (2 radius^2))
//     nonlinearity           raw = lin (1 - a lin / top), lin and raw in DN
//                            (black included), top = 2^bit_depth - 1; a in [0, 0.3]
//     responsivity_error_rel the true responsivity is the stated one times 1 + this
//   calibration_frames:
//     darks_per_exposure     dark frames (lens capped) per exposure; 0: none
//     dark_exposures_s       their exposures (absent: the luminance bracket's)
//     flat: {luminance_cd_m2, exposure_s, frames_averaged}   a uniform source
//     reference: {luminance_cd_m2, uncertainty_rel, exposure_s, size_px}
//                            a square patch of that luminance at the image centre
//     response_curve         true: capture.yaml states the true response
//     responsivity_uncertainty_rel   written to capture.yaml as stated
//
// The board frames (intrinsics views, targets) stay clean: they serve
// geometry only, so a test with a defect compares photometry alone.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/sensor.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {

struct SensorDefects {
  double dark_current_e_per_s = 0;
  double dark_current_fpn_rel = 0;
  double offset_fpn_dn = 0;
  double prnu_rel = 0;
  double vignetting_v1 = 0;
  int dust_count = 0;
  double dust_radius_px = 4;
  double dust_depth = 0.3;
  double nonlinearity = 0;
  double responsivity_error_rel = 0;
  bool any() const;
};

struct CalibrationFrameSpec {
  int darks_per_exposure = 0;
  std::vector<double> dark_exposures_s;
  double flat_luminance_cd_m2 = 0;  // 0: no flat
  double flat_exposure_s = 0;
  int flat_frames_averaged = 1;
  double reference_luminance_cd_m2 = 0;  // 0: no reference
  double reference_uncertainty_rel = 0;
  double reference_exposure_s = 0;
  int reference_size_px = 16;
  bool response_curve = false;
  double responsivity_uncertainty_rel = 0;
  bool any() const;
};

// Parse the sections above (each call reads one mapping and checks its keys).
SensorDefects ParseSensorDefects(const io::YamlMap& m);
CalibrationFrameSpec ParseCalibrationFrameSpec(const io::YamlMap& m);

// The defects drawn for one camera: per pixel (row-major).
struct DefectMaps {
  int width = 0, height = 0;
  std::vector<float> response;       // relative response: PRNU x dust x unstated vignetting x (1 + responsivity error)
  std::vector<float> offset_dn;      // added to every frame
  std::vector<float> dark_e_per_s;   // dark current
};
// Draws the maps with Rng(seed, ...): the same seed gives the same camera.
DefectMaps DrawDefectMaps(const SensorDefects& defects, const CameraIntrinsics& camera, uint64_t seed);

// The camera's response: raw DN from linear DN (the DN a linear camera
// would give, black included). Identity when nonlinearity is 0.
double RawFromLinearDn(const SensorDefects& defects, const SensorModel& sensor, double linear_dn);

// As ExposeToFloat / ExposeToDn (sensor.h, the same noise model and seeding)
// with the defects: electrons = radiance x vignetting x responsivity x
// exposure x response + dark current x exposure (shot noise on both), then
// DN + offset, then the non-linear response, then (ToDn) rounded and clamped.
std::vector<float> ExposeToFloatWithDefects(std::span<const float> radiance, const CameraIntrinsics& camera,
                                            const SensorModel& sensor, const SensorDefects& defects,
                                            const DefectMaps& maps, double exposure_s, uint64_t seed);
std::vector<uint16_t> ExposeToDnWithDefects(std::span<const float> radiance, const CameraIntrinsics& camera,
                                            const SensorModel& sensor, const SensorDefects& defects,
                                            const DefectMaps& maps, double exposure_s, uint64_t seed);

}  // namespace nfp::acquisition
