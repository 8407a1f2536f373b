// nfp check: validates a capture directory and lists every problem at once
// (file, line, field, what is wrong and what would be right), exit status 0
// only when nfp process would accept it. The manifest is read by the same
// code nfp process reads it with (acquisition::ReadCaptureManifest, here
// collecting), and every frame by the readers calibration and resampling use,
// so the check cannot pass what processing then refuses.
#include <cstdio>
#include <memory>
#include <vector>

#include "cli/commands.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/core/error.h"
#include "nfp/io/image.h"
#include "nfp/resample/photometry.h"

namespace nfp::cli {
namespace {

using acquisition::CaptureFrame;
using acquisition::CaptureManifest;

// A board frame (intrinsics view or target), as detection reads it: a 16-bit
// PNG (8-bit is widened) of the camera's size with 1 or 3 channels.
void CheckBoardFrame(const CaptureFrame& f, const CaptureManifest& c) {
  const io::Png16 png = io::ReadPng16(f.path);
  const acquisition::CameraIntrinsics& k = c.nominal_camera;
  if (png.width != k.width_px || png.height != k.height_px) {
    throw Error({.file = f.path.string(),
                 .rule = "is " + std::to_string(png.width) + "x" + std::to_string(png.height) +
                         " px; must be the camera's " + std::to_string(k.width_px) + "x" +
                         std::to_string(k.height_px) + " (capture.yaml camera.width_px, height_px)"});
  }
  if (png.channels != 1 && png.channels != 3) {
    throw Error({.file = f.path.string(),
                 .rule = "has " + std::to_string(png.channels) + " channels; a board frame must have 1 or 3"});
  }
}

int RunCheck(const std::string& dir, bool quiet) {
  std::vector<Error> problems;
  const CaptureManifest c = acquisition::ReadCaptureManifest(dir, &problems);
  // Frames are checked only where the manifest's camera and sensor were read.
  const bool camera_known = c.nominal_camera.width_px > 0 && !c.channels.empty();
  size_t frames = 0;
  auto check = [&](auto&& read) {
    ++frames;
    try {
      read();
    } catch (const Error& e) {
      problems.push_back(e);
    }
  };
  if (camera_known) {
    for (const CaptureFrame& f : c.intrinsics) check([&] { CheckBoardFrame(f, c); });
    for (const acquisition::CapturePosition& p : c.positions) {
      check([&] { CheckBoardFrame(p.target, c); });
      for (const CaptureFrame& f : p.luminance) {
        check([&] {
          resample::ReadFrameDn(f, c.luminance_format, c.png_sample_shift, c.nominal_camera.width_px,
                                c.nominal_camera.height_px, static_cast<int>(c.channels.size()));
        });
      }
    }
    // The photometric calibration's frames are luminance frames too.
    std::vector<CaptureFrame> calibration_frames = c.photometric.darks;
    if (c.photometric.flat) calibration_frames.push_back(c.photometric.flat->frame);
    if (c.photometric.reference) calibration_frames.push_back(c.photometric.reference->frame);
    for (const CaptureFrame& f : calibration_frames) {
      check([&] {
        resample::ReadFrameDn(f, c.luminance_format, c.png_sample_shift, c.nominal_camera.width_px,
                              c.nominal_camera.height_px, static_cast<int>(c.channels.size()));
      });
    }
    // What only the frames together can show (an exposure no dark serves, a
    // flat not positive somewhere, a reference region off its patch), as
    // processing applies them.
    if (problems.empty() && !c.photometric.empty()) {
      check([&] { resample::CameraResponse response(c, c.nominal_camera); });
    }
  }
  if (problems.empty()) {
    if (!quiet) {
      std::printf("check  %s: ok (format version %d, %zu positions, %zu intrinsics views, %zu frames read)\n",
                  dir.c_str(), c.format_version, c.positions.size(), c.intrinsics.size(), frames);
    }
    return 0;
  }
  std::printf("check  %s: %zu problem%s\n", dir.c_str(), problems.size(), problems.size() == 1 ? "" : "s");
  for (const Error& e : problems) std::printf("  %s\n", e.what());
  return 1;
}

}  // namespace

void SetupCheck(CLI::App& app, Run& run) {
  auto dir = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  app.add_option("CAPTURE_DIR", *dir, "capture directory (capture.yaml)")->required();
  app.add_flag("-q,--quiet", *quiet, "print nothing when the capture is fine");
  app.callback([&run, dir, quiet] { run = [dir, quiet] { return RunCheck(*dir, *quiet); }; });
}

}  // namespace nfp::cli
