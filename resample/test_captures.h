// Small simulated captures for the resample tests: the default rig shrunk
// (fewer positions, a 160 x 120 camera, one intrinsics view), simulated once
// per test binary and kept under the temporary directory until it exits.
#pragma once

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <system_error>
#include <unistd.h>
#include <vector>

#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/calibration/calibration.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/grid.h"
#include "nfp/io/npy.h"

namespace nfp::resample::testing {

namespace fs = std::filesystem;

struct RigEdit {
  std::string from, to;
};

struct CaptureSpec {
  std::string name;             // directory name and cache key
  std::string scene;            // a file in configs/scenes, or a full path
  std::vector<RigEdit> edits;   // on top of the shrunk default rig
  GridShape truth_grid{{8, 8, 8, 8}};
  int truth_first_samples = 64;  // then adaptive to the default 1 % target
  bool rgb = false;
  bool exr = false;
};

inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  NFP_CHECK(at != std::string::npos);
  text.replace(at, from.size(), to);
  return text;
}

inline fs::path TestRoot() {
  static const fs::path root = [] {
    const fs::path r = fs::temp_directory_path() / ("nfp_resample_test_" + std::to_string(::getpid()));
    fs::remove_all(r);
    fs::create_directories(r);
    // Removed when the test binary exits.
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(fs::temp_directory_path() / ("nfp_resample_test_" + std::to_string(::getpid())), ec);
    });
    return r;
  }();
  return root;
}

// The shrunk default rig: 160 x 120 px at f = 175 px (the default's field of
// view), one intrinsics view, `positions` positions.
inline std::string SmallRigText(int positions) {
  std::string text = ReadFile(fs::path(NFP_SIM_RIGS_DIR) / "default.yaml", 1 << 20);
  text = Replace(text, "count: 80", "count: " + std::to_string(positions));
  text = Replace(text, "views: 12", "views: 1");
  text = Replace(text, "width_px: 640", "width_px: 160");
  text = Replace(text, "height_px: 480", "height_px: 120");
  text = Replace(text, "fx: 700", "fx: 175");
  text = Replace(text, "fy: 700", "fy: 175");
  text = Replace(text, "cx: 319.5", "cx: 79.5");
  text = Replace(text, "cy: 239.5", "cy: 59.5");
  return text;
}

// Simulates `spec` once per process; later calls return the same directory.
inline fs::path SimulatedCapture(const CaptureSpec& spec, int positions) {
  static std::map<std::string, fs::path> cache;
  if (auto it = cache.find(spec.name); it != cache.end()) return it->second;
  std::string text = SmallRigText(positions);
  for (const RigEdit& e : spec.edits) text = Replace(text, e.from, e.to);
  const fs::path rig_file = TestRoot() / (spec.name + "_rig.yaml");
  WriteFileAtomic(rig_file, text);
  const fs::path scene_file =
      spec.scene.find('/') != std::string::npos ? fs::path(spec.scene) : fs::path(NFP_SCENES_DIR) / (spec.scene + ".yaml");
  acquisition::SimulateOptions options;
  options.truth_grid = spec.truth_grid;
  options.truth_first_samples = spec.truth_first_samples;
  options.truth_max_samples = std::max(options.truth_max_samples, spec.truth_first_samples);
  options.target_subsamples_per_axis = 1;  // resampling never reads the board frames
  options.rgb_frames = spec.rgb;
  options.float_frames = spec.exr;
  const fs::path out = TestRoot() / spec.name;
  const acquisition::SimulateSummary summary = acquisition::SimulateCapture(
      acquisition::LoadRigSpec(rig_file), acquisition::LoadScene(scene_file), rig_file, scene_file, out, options);
  if (std::getenv("NFP_TEST_VERBOSE")) {
    std::fprintf(stderr, "simulated %s: %.2f s (trace %.2f s)\n", spec.name.c_str(), summary.seconds,
                 summary.trace_seconds);
  }
  cache[spec.name] = out;
  return out;
}

// The true calibration of a simulated capture (truth/camera_poses.yaml).
inline calibration::Calibration TrueCalibration(const fs::path& capture) {
  const acquisition::CameraPosesRecord r = acquisition::ReadCameraPosesYaml(capture / "truth" / "camera_poses.yaml");
  return calibration::KnownCalibration(r.true_camera, r.true_camera_from_luminaire, r.angles);
}

// The truth of `patch` with as many channels as `channels`: RGB as stored,
// or its luminance Y for monochrome frames.
inline LightField TruthFor(const fs::path& capture, const std::string& patch, int channels) {
  const LightField rgb = io::ReadLightFieldNpy(capture / "truth" / ("lightfield_" + patch + ".npy"));
  if (channels == rgb.channels()) return rgb;
  NFP_CHECK_EQ(channels, 1);
  LightField y(rgb.shape(), 1);
  for (int64_t i = 0; i < rgb.samples(); ++i) {
    double sum = 0;
    for (int c = 0; c < 3; ++c) sum += kLuminanceWeights[static_cast<size_t>(c)] * rgb.channel(c)[static_cast<size_t>(i)];
    y.channel(0)[static_cast<size_t>(i)] = static_cast<float>(sum);
  }
  return y;
}

// RMS of (a - b) over the cells where mask is set, divided by the RMS of b there.
inline double RelativeRms(const LightField& a, const LightField& b, const std::vector<uint8_t>& mask) {
  double d2 = 0, b2 = 0;
  for (int c = 0; c < a.channels(); ++c) {
    for (int64_t i = 0; i < a.samples(); ++i) {
      if (!mask[static_cast<size_t>(i)]) continue;
      const double x = a.channel(c)[static_cast<size_t>(i)], y = b.channel(c)[static_cast<size_t>(i)];
      d2 += (x - y) * (x - y);
      b2 += y * y;
    }
  }
  return b2 > 0 ? std::sqrt(d2 / b2) : 0.0;
}

}  // namespace nfp::resample::testing
