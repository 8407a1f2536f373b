// The rig file (sim_rigs/*.yaml): everything about a simulated gantry rig
// except the luminaire: gantry geometry, the positions it visits, its error
// distributions and seed, the camera, the calibration board and where it is
// mounted, the intrinsics sequence, and the exposures. Parsed strictly with
// nfp::io::YamlMap: unknown keys, wrong types, NaN / Inf and out-of-range
// values are nfp::Errors naming file, line and column.
//
// Sections (see sim_rigs/default.yaml for a commented example):
//   format_version: 1, name, seed
//   gantry:     arm_length_m, center_in_luminaire_m
//   positions:  layout (equal_area | lat_lon), hemisphere (lower | upper | full),
//               count (equal_area) or lat_step_deg, lon_step_deg (lat_lon)
//   errors:     azimuth_offset_deg, elevation_offset_deg, arm_length_error_m,
//               jitter_deg: {mean, sigma}; mount_offset_m, mount_tilt_deg:
//               {mean: [x, y, z], sigma} (Gaussian; mean optional, default 0);
//               camera: {focal_length_rel, principal_point_px: {mean, sigma},
//               distortion_sigma: [...]}: the true lens against its nominal
//               values (all optional; absent means no error)
//   camera:     nominal intrinsics (ParseCameraIntrinsics: width_px,
//               height_px, fx, fy, cx, cy, distortion in OpenCV order)
//   sensor:     the sensor model (ParseSensorModel)
//   board:      type (chessboard | charuco), inner_corners_x/_y (chessboard)
//               or squares_x/_y, marker_length_m, dictionary (charuco),
//               square_length_m, margin_m, white_reflectance,
//               black_reflectance, and its pose luminaire_from_board:
//               {rvec: [...] (radians), tvec_m: [...]}.
//   intrinsics: views, distance_min_m, distance_max_m, max_tilt_deg
//   exposures:  target_s, luminance_s: [...] (an exposure bracket)
//   defects, calibration_frames (optional): what the camera does that the
//               sensor section does not say, and the photometric
//               calibration frames the capture gets (sensor_defects.h)
//
// The target frame at every position is taken with the lamp off and the board
// in place (a removable target plate on the luminaire mount); the default
// mounts it face down in the plane of the lamp opening, z = 0, centred on the
// gantry axis.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "nfp/acquisition/board.h"
#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/gantry.h"
#include "nfp/acquisition/sensor.h"
#include "nfp/acquisition/sensor_defects.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {

inline constexpr int kRigFormatVersion = 1;

struct IntrinsicsSequenceSpec {
  int views = 20;
  double distance_min_m = 0.4;
  double distance_max_m = 0.9;
  double max_tilt_deg = 45;
};

struct ExposureSpec {
  double target_s = 0.01;
  std::vector<double> luminance_s;  // one frame per entry, an exposure bracket
};

// How the true lens differs from the nominal camera: fx and fy both scaled by
// (1 + focal_length_rel); cx and cy each shifted by principal_point_px
// (independent draws); distortion coefficient i shifted by a zero-mean normal
// of sigma distortion_sigma[i] (OpenCV order, up to 12; missing ones exact).
struct CameraErrorModel {
  NormalDistribution focal_length_rel;
  NormalDistribution principal_point_px;
  std::vector<double> distortion_sigma;
};

// The true camera: nominal plus one draw from `model` with
// PortableNormal(seed, RigStream::kCameraErrors), in the order focal length,
// cx, cy, then the distortion coefficients. Zero sigmas and means give exactly
// `nominal`. Throws nfp::Error for a negative or non-finite sigma, or more
// than 12 distortion sigmas.
CameraIntrinsics DrawTrueCamera(const CameraIntrinsics& nominal, const CameraErrorModel& model, uint64_t seed);

struct RigSpec {
  std::string file;  // where it was read from
  std::string name;
  uint64_t seed = 0;
  GantryGeometry gantry;
  PositionSpec positions;
  GantryErrorModel errors;
  CameraErrorModel camera_errors;
  CameraIntrinsics camera;  // nominal
  SensorModel sensor;
  CalibrationBoard board = CalibrationBoard::Chessboard(9, 6, 0.025);
  Pose luminaire_from_board;
  IntrinsicsSequenceSpec intrinsics;
  ExposureSpec exposures;
  SensorDefects defects;
  CalibrationFrameSpec calibration_frames;
};

// The board section (type, sizes, square_length_m, margin_m and optional
// white_reflectance, black_reflectance), as the rig file and capture.yaml
// write it; luminaire_from_board is read by ParsePose. Neither calls
// CheckAllKeysUsed.
CalibrationBoard ParseBoard(const io::YamlMap& m);
// {rvec: [...] (radians, |rvec| <= 2 pi), tvec_m: [...] (within 1 km)}.
Pose ParsePose(const io::YamlMap& m);

// Parses a whole rig file; every key must be read (CheckAllKeysUsed).
RigSpec ParseRigSpec(const io::YamlMap& root);
RigSpec LoadRigSpec(const std::filesystem::path& path);

// A rig realised: the positions, the drawn errors, nominal and true poses and
// the true camera.
struct RigRealisation {
  CameraIntrinsics true_camera;
  std::vector<GantryAngles> angles;
  GantryErrors errors;
  std::vector<Pose> nominal_camera_from_luminaire;
  std::vector<Pose> true_camera_from_luminaire;
};
// Draws with the rig's seed: DrawGantryErrors and DrawTrueCamera.
RigRealisation RealiseRig(const RigSpec& rig);

// camera_from_board poses of the intrinsics sequence, drawn with
// PortableNormal(rig.seed, RigStream::kIntrinsicsViews):
// distance of the board centre uniform in [distance_min_m, distance_max_m]
// along a ray through a pixel uniform over the central half (in each axis) of
// the image; the board normal tilted from facing the camera by an angle
// uniform in [0, max_tilt_deg] about a uniformly chosen in-plane axis; roll
// uniform in [-30, 30] deg. Uses the pinhole part of rig.camera only.
std::vector<Pose> IntrinsicsViewPoses(const RigSpec& rig);

}  // namespace nfp::acquisition
