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
//
// The photometric calibration (capture.yaml's photometric section, format
// version 2): the log's `dark` rows (files in `darks`, default the images
// folder), a flat field and a luminance reference are converted as
// luminance frames into calibration/, a response curve (response_csv.h)
// joins them, and the section is written after the positions; the header
// must then say format_version: 2 and hold no photometric section of its
// own (one written by hand is copied as it is when nothing is imported
// into it).
#pragma once

#include <filesystem>
#include <vector>

namespace nfp::acquisition {

struct ImportOptions {
  std::filesystem::path header;      // capture.yaml without intrinsics and positions
  std::filesystem::path images;      // the log's file names are relative to this folder
  std::filesystem::path log;         // .csv, .yaml or .yml
  std::filesystem::path intrinsics;  // optional: a folder of board views (every image in it, by name)
  double intrinsics_exposure_s = 0;  // their exposure, required with `intrinsics`
  std::filesystem::path output;      // must not exist, or be an empty directory
  std::filesystem::path darks;       // optional: the folder the log's dark rows name files in
  std::filesystem::path flat;        // optional: a flat-field frame (a uniform source)
  double flat_exposure_s = 0;        // required with `flat`
  int flat_frames_averaged = 1;
  std::filesystem::path reference;   // optional: a frame of a patch of known luminance
  double reference_exposure_s = 0;   // required with `reference`
  std::vector<int> reference_region_px;  // x, y, width, height
  double reference_luminance_cd_m2 = 0;
  double reference_uncertainty_rel = 0;
  std::filesystem::path response;    // optional: the camera's inverse response, CSV raw_dn,linear_dn
};

struct ImportSummary {
  int positions = 0;
  int intrinsics_views = 0;
  int frames = 0;  // image files written
  int dark_frames = 0;
};

// Throws nfp::Error naming the file, line and field of the first problem.
ImportSummary ImportCapture(const ImportOptions& options);

// The inverse, for tests and demonstrations: writes the capture directory
// `capture` (read from its manifest) in the generic layout a real rig leaves
// and ImportCapture reads, into `output` (which must not exist, or be empty):
//   images/pNNNN_target.png, images/pNNNN_lamp_E.png|.exr   the positions' frames
//   intrinsics/view_NNNN.png     the board views
//   darks/dark_NNNN.png|.exr     dark frames
//   flat.png|.exr, reference.png|.exr   the flat field and luminance reference
//   response.csv                 the response curve (raw_dn,linear_dn)
//   positions.csv                the gantry log: file, kind, position,
//                                azimuth_deg, elevation_deg, exposure_s (darks
//                                as rows of kind dark, angles 0)
//   header.yaml                  capture.yaml up to its intrinsics list, less
//                                `simulated: true`
//   import_args.txt              the nfp import options that rebuild the
//                                capture, one per line, paths relative to `output`
// Frames are copied as they are (they already are what import converts to),
// so an import gives the capture's manifest and frames back byte for byte
// (the test Cli.SimulateGenericLayoutImportsToTheSameCapture). Throws
// nfp::Error for a header ImportCapture could not take back (a stated
// responsivity uncertainty: import writes none) or a failed write.
void ExportGenericLayout(const std::filesystem::path& capture, const std::filesystem::path& output);

}  // namespace nfp::acquisition
