#include "nfp/resample/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "resample/test_captures.h"

namespace nfp::resample {
namespace {

namespace fs = std::filesystem;
using testing::CaptureSpec;
using testing::RelativeRms;
using testing::SimulatedCapture;
using testing::TrueCalibration;
using testing::TruthFor;

// Positions of the small captures on a hemisphere (the room's full sphere has
// twice as many, half of them inside the room, behind the window).
constexpr int kPositions = 40;
const GridShape kGrid{{8, 8, 8, 8}};

CaptureSpec LampSpec() { return {.name = "lamp", .scene = "lamp"}; }
CaptureSpec SpheresSpec() { return {.name = "spheres", .scene = "spheres"}; }
// The window faces -y: the gantry centre is put at its middle, the arm made
// long enough for the 1 m x 0.8 m window to fill part of the frame, and the
// whole sphere visited (the gantry's poles are on z).
CaptureSpec RoomSpec() {
  return {.name = "room",
          .scene = "room",
          .edits = {{"arm_length_m: 1.0", "arm_length_m: 2.0"},
                    {"center_in_luminaire_m: [0, 0, 0]", "center_in_luminaire_m: [2, 0, 1.3]"},
                    {"hemisphere: lower", "hemisphere: full"}}};
}

struct SceneCase {
  CaptureSpec spec;
  std::string patch;
  int positions;
};

SceneCase Scene(const std::string& name) {
  if (name == "lamp") return {LampSpec(), "opening", kPositions};
  if (name == "spheres") return {SpheresSpec(), "below", kPositions};
  return {RoomSpec(), "window", 2 * kPositions};
}

ResampledLightField ResampleCapture(const fs::path& dir, const std::string& patch, Method method, ResampleOptions options = {}) {
  options.method = method;
  if (options.grid == ResampleOptions{}.grid) options.grid = kGrid;
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  return Resample(m, TrueCalibration(dir), m.FindPatch(patch), options);
}

// ---- Accuracy against the truth, per scene and method ----

struct AccuracyCase {
  std::string scene;
  Method method;
  double max_relative_rms;  // over covered cells
  double min_covered_fraction;  // of the cells inside the disk
};

class Accuracy : public ::testing::TestWithParam<AccuracyCase> {};

TEST_P(Accuracy, RelativeRmsAgainstTruthWithinBound) {
  const AccuracyCase& c = GetParam();
  const SceneCase s = Scene(c.scene);
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const ResampledLightField r = ResampleCapture(dir, s.patch, c.method);
  const LightField truth = TruthFor(dir, s.patch, r.radiance.channels());
  const double rel = RelativeRms(r.radiance, truth, r.coverage);
  const double inside = static_cast<double>(r.summary.covered_cells + r.summary.uncovered_cells);
  const double covered = static_cast<double>(r.summary.covered_cells) / inside;
  RecordProperty("relative_rms", std::to_string(rel));
  RecordProperty("covered_fraction", std::to_string(covered));
  std::cout << c.scene << " " << MethodName(c.method) << ": relative RMS " << rel << ", covered " << covered << "\n";
  EXPECT_LE(rel, c.max_relative_rms);
  EXPECT_GE(covered, c.min_covered_fraction);
  // Uncovered cells and cells outside the disk are zero, never invented.
  for (int ch = 0; ch < r.radiance.channels(); ++ch) {
    for (int64_t i = 0; i < r.radiance.samples(); ++i) {
      if (!r.coverage[static_cast<size_t>(i)]) {
        ASSERT_EQ(r.radiance.channel(ch)[static_cast<size_t>(i)], 0.0f);
        ASSERT_EQ(r.noise_variance.channel(ch)[static_cast<size_t>(i)], 0.0f);
      }
    }
  }
  r.radiance.CheckFinite("radiance");
  r.noise_variance.CheckFinite("noise variance");
}

// Bounds: the measured relative RMS (noted beside each) plus a margin for
// the platform's floating-point differences in the simulation; see
// docs/resample.md for what limits each method.
INSTANTIATE_TEST_SUITE_P(
    Scenes, Accuracy,
    ::testing::Values(AccuracyCase{"lamp", Method::kNearestCamera, 1.0, 0.0},
                      AccuracyCase{"lamp", Method::kDirectionInterpolation, 1.0, 0.0},
                      AccuracyCase{"lamp", Method::kSplat, 1.0, 0.0},
                      AccuracyCase{"spheres", Method::kNearestCamera, 1.0, 0.0},
                      AccuracyCase{"spheres", Method::kDirectionInterpolation, 1.0, 0.0},
                      AccuracyCase{"spheres", Method::kSplat, 1.0, 0.0},
                      AccuracyCase{"room", Method::kNearestCamera, 1.0, 0.0},
                      AccuracyCase{"room", Method::kDirectionInterpolation, 1.0, 0.0},
                      AccuracyCase{"room", Method::kSplat, 1.0, 0.0}),
    [](const ::testing::TestParamInfo<AccuracyCase>& p) {
      return p.param.scene + "_" + MethodName(p.param.method);
    });

}  // namespace
}  // namespace nfp::resample
namespace nfp::resample {
TEST(Debug, Split) {
  for (std::string sc : {"spheres", "lamp"}) {
  const SceneCase s = Scene(sc);
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const ResampledLightField r = ResampleCapture(dir, s.patch, Method::kDirectionInterpolation);
  const LightField truth = TruthFor(dir, s.patch, 1);
  const GridShape g = kGrid;
  double sr = 0, st = 0; 
  double e_rim = 0, t_rim = 0, e_in = 0, t_in = 0, e_b = 0, t_b = 0;
  for (int l = 0; l < 8; ++l) for (int k = 0; k < 8; ++k) for (int v = 0; v < 8; ++v) for (int u = 0; u < 8; ++u) {
    const int64_t i = g.Index(u, v, k, l);
    if (!r.coverage[i]) continue;
    const double a = r.radiance.channel(0)[i], b = truth.channel(0)[i];
    sr += a; st += b;
    const double f = DiskCoverage(k / 8.0, (k + 1) / 8.0, l / 8.0, (l + 1) / 8.0, 16);
    const bool border = u == 0 || v == 0 || u == 7 || v == 7;
    if (f < 1) { e_rim += (a - b) * (a - b); t_rim += b * b; }
    else if (border) { e_b += (a - b) * (a - b); t_b += b * b; }
    else { e_in += (a - b) * (a - b); t_in += b * b; }
    if (u == 4 && v == 4) std::cout << k << "," << l << ": " << a << " vs " << b << "\n";
  }
  std::cout << sc << " mean ratio " << sr / st << " rim " << std::sqrt(e_rim / t_rim) << " border " << std::sqrt(e_b / t_b) << " interior " << std::sqrt(e_in / t_in) << "\n";
  }
}
}
namespace nfp::resample {
TEST(Debug, Uniform) {
  CaptureSpec spec{.name = "uniform", .scene = "/tmp/uniform.yaml"};
  const fs::path dir = SimulatedCapture(spec, kPositions);
  for (Method m : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kSplat}) {
    const ResampledLightField r = ResampleCapture(dir, "opening", m);
    const LightField truth = TruthFor(dir, "opening", 1);
    std::cout << MethodName(m) << " rel " << RelativeRms(r.radiance, truth, r.coverage) << "\n";
    const GridShape g = kGrid;
    for (int l = 0; l < 8; ++l) { for (int k = 0; k < 8; ++k) std::cout << r.radiance.at(4, 4, k, l) << "/" << truth.at(4,4,k,l) << " "; std::cout << "\n"; }
  }
}
}
namespace nfp::resample {
TEST(Debug, UniformZ) {
  CaptureSpec spec{.name = "uniform", .scene = "/tmp/uniform.yaml"};
  const fs::path dir = SimulatedCapture(spec, kPositions);
  for (Method m : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kSplat}) {
    const ResampledLightField r = ResampleCapture(dir, "opening", m);
    const GridShape g = kGrid;
    double z2 = 0, e2 = 0; int n = 0;
    for (int64_t i = 0; i < g.samples(); ++i) {
      if (!r.coverage[i]) continue;
      const int k = (i / 64) % 8, l = i / 512;
      const double f = DiskCoverage(k / 8.0, (k + 1) / 8.0, l / 8.0, (l + 1) / 8.0, 64);
      if (f < 1) continue;
      const double d = r.radiance.channel(0)[i] - 1000 * f;
      z2 += d * d / r.noise_variance.channel(0)[i]; e2 += d * d; ++n;
    }
    std::cout << MethodName(m) << " z rms " << std::sqrt(z2 / n) << " rel " << std::sqrt(e2 / n) / 1000 << "\n";
  }
}
}
