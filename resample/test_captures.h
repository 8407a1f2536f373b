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

// The area of the unit disk inside [0, x] x [0, y], x, y >= 0, in closed
// form: the rectangle while its corner is inside, else the part left of
// x0 = sqrt(1 - y^2) plus the circular segment from x0 to x, using
// integral sqrt(1 - u^2) du = (u sqrt(1 - u^2) + asin u) / 2.
inline double QuadrantDiskArea(double x, double y) {
  x = std::min(x, 1.0);
  y = std::min(y, 1.0);
  if (x * x + y * y <= 1.0) return x * y;
  const double x0 = std::sqrt(1.0 - y * y);
  auto integral = [](double u) { return 0.5 * (u * std::sqrt(std::max(0.0, 1.0 - u * u)) + std::asin(u)); };
  return x0 * y + integral(x) - integral(x0);
}
// Odd in each coordinate, so any rectangle is four quadrant areas.
inline double SignedDiskArea(double x, double y) {
  return (x < 0 ? -1.0 : 1.0) * (y < 0 ? -1.0 : 1.0) * QuadrantDiskArea(std::abs(x), std::abs(y));
}
// The inside fraction of the Nusselt cell [k0, k1] x [l0, l1] (mu = 2 kappa - 1).
inline double ClosedFormDiskFraction(double k0, double k1, double l0, double l1) {
  const double x0 = 2 * k0 - 1, x1 = 2 * k1 - 1, y0 = 2 * l0 - 1, y1 = 2 * l1 - 1;
  const double area = SignedDiskArea(x1, y1) - SignedDiskArea(x0, y1) - SignedDiskArea(x1, y0) + SignedDiskArea(x0, y0);
  return area / ((x1 - x0) * (y1 - y0));
}

// The closed form of the uniform scene: 1000 cd/m^2 times each direction
// cell's inside fraction (ClosedFormDiskFraction, not the library's
// DiskCoverage that the resampler itself uses).
inline LightField UniformTruth(const GridShape& g) {
  LightField f(g, 1);
  for (int l = 0; l < g.nl(); ++l) {
    for (int k = 0; k < g.nk(); ++k) {
      const double fraction = ClosedFormDiskFraction(double(k) / g.nk(), double(k + 1) / g.nk(), double(l) / g.nl(),
                                                     double(l + 1) / g.nl());
      for (int v = 0; v < g.nv(); ++v) {
        for (int u = 0; u < g.nu(); ++u) f.at(u, v, k, l) = static_cast<float>(1000.0 * fraction);
      }
    }
  }
  return f;
}

}  // namespace nfp::resample::testing
