// Reading a capture directory's manifest (capture.yaml, docs/design.md):
// what calibration, resampling and the pipeline know about a capture. A real
// rig and the simulator write the same file; nothing here reads truth/.
//
// Validation is strict and happens before any image is opened: unknown keys,
// wrong types, NaN / Inf and out-of-range numbers, frame paths that are
// absolute or leave the directory, missing frame files, duplicate position
// indices, and a board, camera or sensor the rest of the pipeline cannot use
// are nfp::Errors naming capture.yaml, the line, column and field.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "nfp/acquisition/board.h"
#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/gantry.h"
#include "nfp/acquisition/sensor.h"
#include "nfp/core/error.h"
#include "nfp/core/patch.h"

namespace nfp::acquisition {

// One image file and its exposure. `file` is as written in the manifest
// (relative to the capture directory); `path` is absolute.
struct CaptureFrame {
  std::string file;
  std::filesystem::path path;
  double exposure_s = 0;
};

struct CapturePosition {
  int index = 0;
  GantryAngles nominal_angles;  // encoder readings
  CaptureFrame target;          // the board, lamp off
  std::vector<CaptureFrame> luminance;  // lamp on, ascending exposure (a bracket)
};

// The camera's photometric calibration (capture.yaml's optional `photometric`
// section, format version 2; docs/capture-format.md): what turns a frame's
// DN into luminance beyond the sensor section's model. Every frame here is
// in the luminance frames' format. Used by resample/camera_response.h.
struct FlatFieldFrame {
  CaptureFrame frame;      // a uniform source filling the view (lamp off)
  int frames_averaged = 1; // the file is the mean of this many exposures
};
struct ResponseCurve {     // raw DN (as stored, black included) -> linear DN, piecewise linear
  std::vector<double> raw_dn, linear_dn;  // both strictly ascending, same length >= 2
};
struct LuminanceReference {
  CaptureFrame frame;      // a patch of known luminance in view (lamp off)
  int x_px = 0, y_px = 0, width_px = 0, height_px = 0;  // the patch's pixels, inside the image
  double luminance_cd_m2 = 0;
  double uncertainty_rel = 0;  // standard uncertainty of luminance_cd_m2, relative
};
struct PhotometricCalibrationFrames {
  std::vector<CaptureFrame> darks;  // lens capped; any exposures, any number of each
  std::optional<FlatFieldFrame> flat;
  std::optional<ResponseCurve> response;
  std::optional<LuminanceReference> reference;
  // Standard uncertainty of sensor.responsivity, relative: the absolute
  // scale's when there is no reference (0: not stated).
  double responsivity_uncertainty_rel = 0;
  bool empty() const {
    return darks.empty() && !flat && !response && !reference && responsivity_uncertainty_rel == 0;
  }
};

struct CaptureManifest {
  std::filesystem::path directory;  // absolute
  int format_version = 0;
  bool simulated = false;
  std::string rig_name;
  std::string rig_type;             // "two_axis_gantry"
  GantryGeometry gantry;            // nominal
  CameraIntrinsics nominal_camera;  // the datasheet's values
  SensorModel sensor;
  int png_sample_shift = 0;         // 16 - bit_depth: DN << shift in 16-bit PNGs
  std::vector<std::string> channels;  // {"Y"} or {"R", "G", "B"}
  PixelFormat luminance_format = PixelFormat::kPng16;
  CalibrationBoard board = CalibrationBoard::Chessboard(9, 6, 0.025);
  Pose luminaire_from_board;        // the target plate on the mount
  std::vector<Patch> patches;
  std::vector<CaptureFrame> intrinsics;  // board views for intrinsic calibration
  std::vector<CapturePosition> positions;
  PhotometricCalibrationFrames photometric;  // empty in a version 1 file

  // The nominal pose of position `i` (0-based into `positions`): its encoder
  // angles on the nominal gantry geometry.
  Pose NominalCameraFromLuminaire(size_t i) const;
  // The patch called `name`; throws nfp::Error listing the patch names.
  const Patch& FindPatch(const std::string& name) const;
};

// Reads and validates `capture_dir`/capture.yaml (see the header comment).
// Throws nfp::Error if the directory or manifest is missing or invalid.
CaptureManifest ReadCaptureManifest(const std::filesystem::path& capture_dir);
// The same, for `nfp check`: each section's and each list entry's first
// problem is appended to `problems` and reading goes on, so one run lists
// them all. Still throws for what stops reading altogether: no directory, no
// capture.yaml, a YAML syntax error, a format_version this build does not
// read. With problems, the manifest returned is incomplete (entries with a
// problem are left out) and must not be processed.
CaptureManifest ReadCaptureManifest(const std::filesystem::path& capture_dir, std::vector<Error>* problems);

}  // namespace nfp::acquisition
