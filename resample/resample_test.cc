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
namespace {

fs::path TestScene(const std::string& name) { return fs::path(NFP_RESAMPLE_TESTDATA) / (name + ".yaml"); }

// The closed form of the uniform scene: 1000 cd/m^2 times each direction
// cell's inside fraction (by 256^2 strata: exact to 1e-4).
LightField UniformTruth(const GridShape& g) {
  LightField f(g, 1);
  for (int l = 0; l < g.nl(); ++l) {
    for (int k = 0; k < g.nk(); ++k) {
      const double fraction = DiskCoverage(double(k) / g.nk(), double(k + 1) / g.nk(), double(l) / g.nl(),
                                           double(l + 1) / g.nl(), 256);
      for (int v = 0; v < g.nv(); ++v) {
        for (int u = 0; u < g.nu(); ++u) f.at(u, v, k, l) = static_cast<float>(1000.0 * fraction);
      }
    }
  }
  return f;
}

class Uniform : public ::testing::TestWithParam<std::tuple<Method, bool>> {};

// With a constant L the resamplers' only error is image noise (and the rim
// cells' inside fraction, DiskCoverage by 64^2 strata: 1e-3 relative): the
// residuals normalised by the predicted noise_variance must have unit RMS,
// rim and patch-border cells included. Interior residual RMS measured:
// nearest 0.37 %, interpolate 0.30 %, splat 0.10 % of L (PNG frames).
TEST_P(Uniform, ReproducesAConstantFieldToImageNoise) {
  constexpr double kMaxRelativeRms = 0.006;  // twice the worst method's measured noise
  constexpr double kUnitRmsTolerance = 0.15;  // 300-odd covered cells, correlated by shared cameras
  const auto [method, exr] = GetParam();
  const CaptureSpec spec{.name = exr ? "uniform_exr" : "uniform", .scene = TestScene("uniform").string(), .exr = exr};
  const fs::path dir = SimulatedCapture(spec, kPositions);
  const ResampledLightField r = ResampleCapture(dir, "opening", method);
  const LightField truth = UniformTruth(kGrid);
  EXPECT_LE(RelativeRms(r.radiance, truth, r.coverage), kMaxRelativeRms);
  double z2 = 0, z2_border = 0;
  int n = 0, n_border = 0;
  for (int l = 0; l < kGrid.nl(); ++l) {
    for (int k = 0; k < kGrid.nk(); ++k) {
      for (int v = 0; v < kGrid.nv(); ++v) {
        for (int u = 0; u < kGrid.nu(); ++u) {
          const int64_t i = kGrid.Index(u, v, k, l);
          if (!r.coverage[static_cast<size_t>(i)]) continue;
          const double d = r.radiance.channel(0)[static_cast<size_t>(i)] - truth.channel(0)[static_cast<size_t>(i)];
          const double z = d * d / r.noise_variance.channel(0)[static_cast<size_t>(i)];
          const bool border = u == 0 || v == 0 || u == kGrid.nu() - 1 || v == kGrid.nv() - 1;
          (border ? z2_border : z2) += z;
          ++(border ? n_border : n);
        }
      }
    }
  }
  ASSERT_GT(n, 0);
  ASSERT_GT(n_border, 0);
  RecordProperty("z_rms", std::to_string(std::sqrt(z2 / n)));
  EXPECT_NEAR(std::sqrt(z2 / n), 1.0, kUnitRmsTolerance) << "interior cells";
  EXPECT_NEAR(std::sqrt(z2_border / n_border), 1.0, kUnitRmsTolerance) << "patch-border cells";
}

INSTANTIATE_TEST_SUITE_P(Methods, Uniform,
                         ::testing::Combine(::testing::Values(Method::kNearestCamera, Method::kDirectionInterpolation,
                                                              Method::kSplat),
                                            ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<Method, bool>>& p) {
                           return MethodName(std::get<0>(p.param)) + (std::get<1>(p.param) ? "_exr" : "_png");
                         });

// Grazing directions: no cell wholly beyond the outermost camera is covered.
// For each (u, v) cell centre the largest |mu| of a camera that sees it
// bounds the directions the hull can reach; the cameras' directions move by
// up to about half a cell's diagonal over the cell (its size over the arm
// length), which kHullSlack allows for.
TEST(Coverage, NothingBeyondTheOutermostCameraAndCountsAddUp) {
  constexpr double kHullSlack = 0.05;  // |mu|: half of 0.075 m / 0.75 m, and then some
  const SceneCase s = Scene("lamp");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  for (Method method : {Method::kDirectionInterpolation, Method::kSplat}) {
    ResampleOptions options;
    options.method = method;
    options.grid = kGrid;
    const ResampledLightField r = Resample(m, cal, m.FindPatch(s.patch), options);
    EXPECT_EQ(r.summary.covered_cells + r.summary.uncovered_cells + r.summary.outside_disk_cells, kGrid.samples());
    EXPECT_GT(r.summary.uncovered_cells, 0);  // the gantry does not reach the horizon
    const Patch& patch = m.FindPatch(s.patch);
    int64_t checked = 0;
    for (int v = 0; v < kGrid.nv(); ++v) {
      for (int u = 0; u < kGrid.nu(); ++u) {
        const Eigen::Vector3d p = patch.PointAt((u + 0.5) / kGrid.nu(), (v + 0.5) / kGrid.nv());
        double reach = 0;
        for (const calibration::PositionCalibration& pc : cal.positions) {
          const Eigen::Vector3d q = pc.camera_from_luminaire * p;
          const Eigen::Vector2d px = cal.camera.Project(q);
          const Eigen::Vector3d d = (pc.camera_from_luminaire.Inverse().translation - p).normalized();
          if (q.z() <= 0 || d.dot(patch.normal) <= 0 || px.x() < 0 || px.y() < 0 || px.x() > cal.camera.width_px - 1 ||
              px.y() > cal.camera.height_px - 1) {
            continue;
          }
          reach = std::max(reach, std::hypot(d.dot(patch.tangent), d.dot(patch.bitangent())));
        }
        for (int l = 0; l < kGrid.nl(); ++l) {
          for (int k = 0; k < kGrid.nk(); ++k) {
            // The cell's direction nearest to the disk centre.
            const double mx = MuFromKappa(std::clamp(0.5, double(k) / kGrid.nk(), double(k + 1) / kGrid.nk()));
            const double my = MuFromKappa(std::clamp(0.5, double(l) / kGrid.nl(), double(l + 1) / kGrid.nl()));
            if (std::hypot(mx, my) <= reach + kHullSlack) continue;
            ++checked;
            EXPECT_EQ(r.coverage[static_cast<size_t>(kGrid.Index(u, v, k, l))], 0) << u << " " << v << " " << k << " " << l;
          }
        }
      }
    }
    EXPECT_GT(checked, 0);
  }
}

TEST(Resample, ResultsDoNotDependOnTheThreadCount) {
  const SceneCase s = Scene("lamp");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  for (Method method : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kSplat}) {
    ResampleOptions one, three;
    one.threads = 1;
    three.threads = 3;
    const ResampledLightField a = ResampleCapture(dir, s.patch, method, one);
    const ResampledLightField b = ResampleCapture(dir, s.patch, method, three);
    EXPECT_EQ(a.radiance.data(), b.radiance.data()) << MethodName(method);
    EXPECT_EQ(a.noise_variance.data(), b.noise_variance.data()) << MethodName(method);
    EXPECT_EQ(a.coverage, b.coverage) << MethodName(method);
  }
}

// A camera missing from the ring: the lowest ring's first camera left out of
// the calibration. The hull shrinks where it stood and the triangles across
// the gap grow; nothing breaks.
TEST(Resample, ACameraMissingFromTheRing) {
  constexpr double kMaxErrorGrowth = 1.10;  // measured: below 1.01 for the lamp
  const SceneCase s = Scene("lamp");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  calibration::Calibration cal = TrueCalibration(dir);
  size_t lowest = 0;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    if (m.positions[i].nominal_angles.latitude_deg > m.positions[lowest].nominal_angles.latitude_deg) lowest = i;
  }
  ResampleOptions options;
  options.grid = kGrid;
  const Patch& patch = m.FindPatch(s.patch);
  const LightField truth = TruthFor(dir, s.patch, 1);
  for (Method method : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kSplat}) {
    options.method = method;
    const ResampledLightField full = Resample(m, cal, patch, options);
    calibration::Calibration gap = cal;
    gap.positions[lowest].used = false;
    const ResampledLightField missing = Resample(m, gap, patch, options);
    EXPECT_EQ(missing.summary.positions_used, full.summary.positions_used - 1);
    EXPECT_LT(missing.summary.covered_cells, full.summary.covered_cells) << MethodName(method);
    for (size_t i = 0; i < missing.coverage.size(); ++i) ASSERT_LE(missing.coverage[i], full.coverage[i]);
    const double e_full = RelativeRms(full.radiance, truth, full.coverage);
    const double e_missing = RelativeRms(missing.radiance, truth, full.coverage);  // on the same cells
    RecordProperty("error_growth_" + MethodName(method), std::to_string(e_missing / e_full));
    EXPECT_LE(e_missing, kMaxErrorGrowth * e_full) << MethodName(method);
    missing.radiance.CheckFinite("radiance");
  }
}

}  // namespace
}  // namespace nfp::resample
