// Building a capture directory from what a real rig produces (`nfp import`,
// docs/capture-format.md "Importing"): a folder of images, a gantry log
// (gantry_log.h), an optional folder of intrinsics board views, and a header:
// a capture.yaml without its `intrinsics` and `positions` lists (format,
// rig, camera, sensor, board, patches; the same keys, written by hand once
// per rig).
//
// Images are converted to the capture's layout (capture.h): board frames
// (targets, intrinsics views) from 8- or 16-bit PNG, TIFF or JPEG, grey or
// RGB, to 16-bit PNG (8-bit samples times 257, as OpenImageIO widens them);
// luminance frames keep their values: 16-bit integer samples are taken as
// the camera stored them (DN << png_sample_shift), 8-bit ones as DN of an
// 8-bit sensor (shifted by 8), float samples (EXR, float TIFF) as float DN
// for `luminance_frames: exr_float_dn`. The result is read back with
// ReadCaptureManifest before it is moved into place, so a capture that
// exists is one nfp reads; on any error nothing is left at the output.
#pragma once

#include <filesystem>

namespace nfp::acquisition {

struct ImportOptions {
  std::filesystem::path header;      // capture.yaml without intrinsics and positions
  std::filesystem::path images;      // the log's file names are relative to this folder
  std::filesystem::path log;         // .csv, .yaml or .yml
  std::filesystem::path intrinsics;  // optional: a folder of board views (every image in it, by name)
  double intrinsics_exposure_s = 0;  // their exposure, required with `intrinsics`
  std::filesystem::path output;      // must not exist, or be an empty directory
};

struct ImportSummary {
  int positions = 0;
  int intrinsics_views = 0;
  int frames = 0;  // image files written
};

// Throws nfp::Error naming the file, line and field of the first problem.
ImportSummary ImportCapture(const ImportOptions& options);

}  // namespace nfp::acquisition
