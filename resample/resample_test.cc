#include "nfp/resample/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"
#include "resample/internal.h"
#include "resample/test_captures.h"

namespace nfp::resample {
namespace {

namespace fs = std::filesystem;
using testing::CaptureSpec;
using testing::RelativeRms;
using testing::SimulatedCapture;
using testing::TrueCalibration;
using testing::TruthFor;
using testing::ClosedFormDiskFraction;
using testing::UniformTruth;

// Positions of the small captures on a hemisphere (the room's full sphere has
// twice as many, half of them inside the room, behind the window, of no use).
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
  double regression_ceiling;  // relative RMS over covered cells: measured + 10 %, not an accuracy claim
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
  std::cout << c.scene << " " << MethodName(c.method) << ": relative RMS " << rel << ", covered " << covered
            << (c.method == Method::kDepthInterpolation ? (r.summary.depth_aperture ? ", aperture" : ", open") : "") << "\n";
  EXPECT_LE(rel, c.regression_ceiling);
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

// Regression ceilings, not accuracy claims: the measured relative RMS (in the
// comment) plus 10 % for the platform's floating-point differences in the
// simulation, so that a change that makes a method worse fails here. The
// accuracy itself is measured against converged truths in docs/accuracy.md
// (scripts/accuracy.py) and tests/pipeline_e2e_test.cc. What limits them
// is the angular sampling: 40 cameras over the direction disk are about one
// per 1.2 direction cells of an 8^4 grid, against the lamp's mirror louvers
// and the spheres' silhouettes; the truth is itself a 3^4-sample Monte-Carlo
// average, and the room's frames carry path-tracing noise (4 paths per pixel
// through diffuse interreflections), both inside the measured figure. The
// uniform scene (below) shows the machinery's own floor. Depth-aware
// interpolation removes most of the parallax error of looking the cameras up
// at the patch plane (lamp 0.48 -> 0.13, spheres 0.31 -> 0.15, room 0.66 ->
// 0.38 in the same captures). Coverage: the
// gantry's lowest ring leaves the outer directions uncovered (measured 86.7 %
// of the disk's cells covered on the hemisphere, 90.6 % for the room).
INSTANTIATE_TEST_SUITE_P(
    Scenes, Accuracy,
    ::testing::Values(AccuracyCase{"lamp", Method::kNearestCamera, 0.58, 0.85},           // 0.529
                      AccuracyCase{"lamp", Method::kDirectionInterpolation, 0.53, 0.85},  // 0.482
                      AccuracyCase{"lamp", Method::kSplat, 0.47, 0.85},                   // 0.421
                      AccuracyCase{"spheres", Method::kNearestCamera, 0.38, 0.85},        // 0.347
                      AccuracyCase{"spheres", Method::kDirectionInterpolation, 0.34, 0.85},  // 0.305
                      AccuracyCase{"spheres", Method::kSplat, 0.36, 0.85},                // 0.328
                      AccuracyCase{"room", Method::kNearestCamera, 0.77, 0.80},           // 0.702
                      AccuracyCase{"room", Method::kDirectionInterpolation, 0.72, 0.80},  // 0.657
                      AccuracyCase{"room", Method::kSplat, 0.84, 0.80},                   // 0.766
                      AccuracyCase{"lamp", Method::kDepthInterpolation, 0.14, 0.85},      // 0.126
                      AccuracyCase{"spheres", Method::kDepthInterpolation, 0.165, 0.85},  // 0.149
                      AccuracyCase{"room", Method::kDepthInterpolation, 0.42, 0.80}),     // 0.383
    [](const ::testing::TestParamInfo<AccuracyCase>& p) {
      return p.param.scene + "_" + MethodName(p.param.method);
    });

}  // namespace
}  // namespace nfp::resample
namespace nfp::resample {
namespace {

fs::path TestScene(const std::string& name) { return fs::path(NFP_RESAMPLE_TESTDATA) / (name + ".yaml"); }

// The library's rim fractions (DiskCoverage with the resampler's 64^2 strata)
// against the closed form. A stratum the circle crosses is counted whole or
// not at all, off by less than its 1/4096 of the cell; the circle crosses up
// to about 128 of them, with errors of either sign, so a cell errs by about
// sqrt(128) / 4096 / sqrt(3) = 1.6e-3 at most by chance. Measured on 32^2
// cells: worst 8.1e-4, RMS 3.6e-4; held to 2e-3 and 1e-3.
TEST(RimCells, InsideFractionsAgreeWithTheClosedForm) {
  constexpr int kCells = 32, kStrata = 64;
  double worst = 0, sum2 = 0, total_closed = 0;
  int rim = 0;
  for (int l = 0; l < kCells; ++l) {
    for (int k = 0; k < kCells; ++k) {
      const double k0 = double(k) / kCells, k1 = double(k + 1) / kCells, l0 = double(l) / kCells, l1 = double(l + 1) / kCells;
      const double closed = ClosedFormDiskFraction(k0, k1, l0, l1);
      const double strata = DiskCoverage(k0, k1, l0, l1, kStrata);
      total_closed += closed;
      if (closed > 1e-12 && closed < 1 - 1e-12) {  // rounding of the closed form: 1e-14
        ++rim;
        worst = std::max(worst, std::abs(strata - closed));
        sum2 += (strata - closed) * (strata - closed);
      } else {
        EXPECT_NEAR(strata, closed, 1e-12) << k << " " << l;  // wholly inside or outside
      }
    }
  }
  std::cout << rim << " rim cells: worst " << worst << ", RMS " << std::sqrt(sum2 / rim) << " of a cell\n";
  EXPECT_NEAR(total_closed / (kCells * kCells), M_PI / 4, 1e-12);  // the closed form sums to the disk
  EXPECT_GT(rim, 0);
  EXPECT_LE(worst, 2e-3);
  EXPECT_LE(std::sqrt(sum2 / rim), 1e-3);
}

// A radiance with angular detail at the rim, rippling with theta every 8
// degrees (the camera spacing at 320 positions), averaged over each direction
// cell by the lattice's sub-samples and by 256^2 strata (the reference: its
// own error is below 1e-4 of the mean). With 2 x 2 sub-samples everywhere a
// cell at 80 degrees averages directions 6 degrees apart and misses the
// ripple; taking sub-samples as the cell's span in angle asks keeps their
// spacing near the normal's. Measured on the 241 cells beyond 60 degrees:
// RMS relative error 2 x 2 everywhere 0.169, grazing up to 8 9.6e-3. Held
// to a tenth of the fixed lattice's (the claim), and to 1.2e-2 (a
// regression ceiling: the measurement plus a quarter).
TEST(SampleLattice, GrazingCellsTakeSubsamplesAsTheirAngleAsks) {
  constexpr int kCells = 32, kReference = 256;
  const GridShape grid{{1, 1, kCells, kCells}};
  const internal::SampleLattice fixed(grid, 1, 2, 2), grazing(grid, 1, 2, 8);
  auto radiance = [](double mx, double my) {
    const double theta = std::asin(std::min(1.0, std::hypot(mx, my)));
    return 1.0 + 0.5 * std::cos(theta / (8.0 * M_PI / 180.0) * 2 * M_PI);
  };
  auto lattice_mean = [&](const internal::SampleLattice& lattice, size_t kl) {
    double sum = 0;
    for (const Eigen::Vector2d& q : lattice.directions[kl]) sum += radiance(q.x(), q.y());
    return sum / static_cast<double>(lattice.directions[kl].size());
  };
  double fixed2 = 0, grazing2 = 0;
  int cells = 0;
  for (int l = 0; l < kCells; ++l) {
    for (int k = 0; k < kCells; ++k) {
      const size_t kl = static_cast<size_t>(l) * kCells + k;
      const double k0 = double(k) / kCells, k1 = double(k + 1) / kCells, l0 = double(l) / kCells, l1 = double(l + 1) / kCells;
      // As many sub-samples as 2 x 2 near the normal, never fewer, at most 8 x 8.
      EXPECT_EQ(internal::GrazingSubsamples(k0, k1, l0, l1, 2, 2), 2);
      const int s = internal::GrazingSubsamples(k0, k1, l0, l1, 2, 8);
      EXPECT_GE(s, 2);
      EXPECT_LE(s, 8);
      if (grazing.directions[kl].size() < 4) continue;  // slivers: one centroid in both
      double sum = 0;
      int n = 0;
      for (int j = 0; j < kReference; ++j) {
        for (int i = 0; i < kReference; ++i) {
          const double mx = MuFromKappa(k0 + (k1 - k0) * (i + 0.5) / kReference);
          const double my = MuFromKappa(l0 + (l1 - l0) * (j + 0.5) / kReference);
          if (mx * mx + my * my >= 1.0) continue;
          sum += radiance(mx, my);
          ++n;
        }
      }
      const Eigen::Vector2d c = grazing.directions[kl][0];
      if (n == 0 || std::asin(std::min(1.0, c.norm())) < 60.0 * M_PI / 180.0) continue;
      const double reference = sum / n;
      fixed2 += std::pow(lattice_mean(fixed, kl) / reference - 1, 2);
      grazing2 += std::pow(lattice_mean(grazing, kl) / reference - 1, 2);
      ++cells;
    }
  }
  ASSERT_GT(cells, 100);
  const double fixed_rms = std::sqrt(fixed2 / cells), grazing_rms = std::sqrt(grazing2 / cells);
  std::cout << cells << " cells beyond 60 deg: RMS relative error 2 x 2 " << fixed_rms << ", grazing up to 8 " << grazing_rms
            << "\n";
  EXPECT_LE(grazing_rms, fixed_rms / 10);
  EXPECT_LE(grazing_rms, 1.2e-2);
}

// The uniform scene needs no bracket: one exposure of 4800 electrons on axis.
const testing::RigEdit kOneExposure{"luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.032]"};
CaptureSpec UniformSpec(bool exr_rgb) {
  return {.name = exr_rgb ? "uniform_exr_rgb" : "uniform",
          .scene = TestScene("uniform").string(),
          .edits = {kOneExposure},
          .rgb = exr_rgb,
          .exr = exr_rgb};
}

class Uniform : public ::testing::TestWithParam<std::tuple<Method, bool>> {};

// With a constant L the resamplers' only error is image noise (and the rim
// cells' inside fraction, DiskCoverage by 64^2 strata: 1e-3 relative): the
// residuals normalised by the predicted noise_variance must have unit RMS,
// rim and patch-border cells included. Interior residual RMS measured:
// nearest 0.37 %, interpolate 0.30 %, splat 0.10 % of L (PNG frames).
TEST_P(Uniform, ReproducesAConstantFieldToImageNoise) {
  constexpr double kMaxRelativeRms = 0.006;  // twice the worst method's measured noise
  const auto [method, exr] = GetParam();
  // 300-odd covered cells, correlated by shared cameras: 0.15. Splatting's
  // pull-push blends a cell of weight < 1 with a parent that contains it and
  // propagates the variance as if they were independent: an underestimate
  // where the kernel weight is thin (measured z RMS 1.15 on border cells).
  const double kUnitRmsTolerance = method == Method::kSplat ? 0.25 : 0.15;
  const fs::path dir = SimulatedCapture(UniformSpec(exr), kPositions);
  const ResampledLightField r = ResampleCapture(dir, "opening", method);
  ASSERT_EQ(r.radiance.channels(), exr ? 3 : 1);
  LightField truth(kGrid, r.radiance.channels());
  const LightField y = UniformTruth(kGrid);
  for (int c = 0; c < truth.channels(); ++c) std::copy(y.channel(0).begin(), y.channel(0).end(), truth.channel(c).begin());
  EXPECT_LE(RelativeRms(r.radiance, truth, r.coverage), kMaxRelativeRms);
  double z2 = 0, z2_border = 0;
  int n = 0, n_border = 0;
  for (int l = 0; l < kGrid.nl(); ++l) {
    for (int k = 0; k < kGrid.nk(); ++k) {
      for (int v = 0; v < kGrid.nv(); ++v) {
        for (int u = 0; u < kGrid.nu(); ++u) {
          const int64_t i = kGrid.Index(u, v, k, l);
          if (!r.coverage[static_cast<size_t>(i)]) continue;
          const int c = (u + v) % r.radiance.channels();  // a different channel in turn: independent noise
          const double d = r.radiance.channel(c)[static_cast<size_t>(i)] - truth.channel(c)[static_cast<size_t>(i)];
          const double z = d * d / r.noise_variance.channel(c)[static_cast<size_t>(i)];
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
                                                              Method::kSplat, Method::kDepthInterpolation),
                                            ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<Method, bool>>& p) {
                           return MethodName(std::get<0>(p.param)) + (std::get<1>(p.param) ? "_exr_rgb" : "_png_y");
                         });

// ---- Depth-aware interpolation ----

// A flat, uniform emitter gives the sweep nothing to tell depths apart: every
// layer agrees as well, and the tie goes to the patch plane; the pilot then
// keeps the range to its first layer (one pixel of parallax on the normal),
// which the sweep's layers, a quarter pixel apart there (cos 75 deg), split
// into 4: 5 layers with the patch plane. Model only what the scene requires.
TEST(DepthSweep, AUniformEmitterStaysAtThePatchPlane) {
  const fs::path dir = SimulatedCapture(UniformSpec(false), kPositions);
  const ResampledLightField r = ResampleCapture(dir, "opening", Method::kDepthInterpolation);
  EXPECT_TRUE(r.summary.depth_range_from_data);
  EXPECT_EQ(r.summary.depth_median_m, 0.0);
  EXPECT_GE(r.summary.depth_at_patch_plane, 0.9);
  EXPECT_LE(r.summary.depth_layers, 5);
}

// Strips 5 cm behind the opening (testdata/stripes.yaml): the depth the
// images agree on is the strips', and looking the cameras up there beats
// interpolating at the patch plane, whose error is the strips' parallax.
TEST(DepthSweep, FindsAPlaneBehindThePatchAndBeatsThePatchPlane) {
  constexpr double kStripsDepthM = 0.05;
  // Measured 0.062 against 0.077 (0.81): what is left is the cells' spatial
  // averages at strip edges and the rim, which depth does not change.
  constexpr double kMaxRatio = 0.9;
  const CaptureSpec spec = {.name = "stripes", .scene = TestScene("stripes").string(), .edits = {kOneExposure}};
  const fs::path dir = SimulatedCapture(spec, kPositions);
  // 4^2 spatial points per cell: the strips' edges inside the 8^4 grid's
  // cells (7.5 cm) need them, or the cells' spatial averages (shared by both
  // methods: 0.10 relative RMS at 2^2) hide the parallax.
  ResampleOptions options;
  options.spatial_subsamples_per_axis = 4;
  const ResampledLightField depth = ResampleCapture(dir, "opening", Method::kDepthInterpolation, options);
  const ResampledLightField plane = ResampleCapture(dir, "opening", Method::kDirectionInterpolation, options);
  const LightField truth = TruthFor(dir, "opening", 1);
  const double depth_rms = RelativeRms(depth.radiance, truth, depth.coverage);
  const double plane_rms = RelativeRms(plane.radiance, truth, plane.coverage);
  std::cout << "stripes: depth " << depth_rms << ", patch plane " << plane_rms << ", median depth "
            << depth.summary.depth_median_m << " m of " << depth.summary.depth_layers << " layers to "
            << depth.summary.depth_max_m << " m\n";
  // Within one layer's spacing (a pixel of parallax) of the strips.
  EXPECT_NEAR(depth.summary.depth_median_m, kStripsDepthM, depth.summary.depth_step_m);
  EXPECT_GE(depth.summary.depth_max_m, kStripsDepthM);
  EXPECT_LT(depth_rms, kMaxRatio * plane_rms);
}

// Rays that pass beside a glowing sphere into the dark stay dark. With each
// layer's disagreement measured against its own light alone, a dark layer
// where one camera of the sweep catches a sphere's edge in one tap cost more
// than the patch plane where half of them see the sphere, and the dark rays
// took the spheres' light: the flux came out high, the excess in the cells
// that are dark in the truth (docs/resample.md, "Known limits").
TEST(DepthSweep, RaysBesideTheSpheresStayDark) {
  // Measured on this capture: flux 1.0198 and 0.0070 of it added to the dark
  // cells before the ray's light floor (depth.cc, kRayLightFloor), 1.0117
  // and 0.0048 after; the bounds lie between.
  constexpr double kMaxFluxRatio = 1.015;
  constexpr double kFluxExcessBefore = 0.0198;  // what the bound catches
  constexpr double kMaxDarkGain = 0.006;  // of the true flux, in cells below kDarkCell
  constexpr double kDarkCell = 0.02;      // of the mean covered cell: the truth holds no sphere there
  const SceneCase s = Scene("spheres");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  ResampleOptions options;
  options.spatial_subsamples_per_axis = 4;  // as the balanced preset
  const ResampledLightField r = ResampleCapture(dir, s.patch, Method::kDepthInterpolation, options);
  const LightField truth = TruthFor(dir, s.patch, 1);
  const LightField truth_var = io::ReadLightFieldNpy(dir / "truth" / ("lightfield_" + s.patch + "_noise_variance.npy"));
  double true_flux = 0, flux = 0, covered = 0, flux_var = 0;
  for (int64_t i = 0; i < truth.samples(); ++i) {
    if (!r.coverage[static_cast<size_t>(i)]) continue;
    true_flux += truth.channel(0)[static_cast<size_t>(i)];
    flux += r.radiance.channel(0)[static_cast<size_t>(i)];
    ++covered;
    // Y's variance, bounded above as if the channels' noise were fully correlated.
    double sigma = 0;
    for (int c = 0; c < truth_var.channels(); ++c) {
      sigma += (truth_var.channels() == 3 ? kLuminanceWeights[static_cast<size_t>(c)] : 1.0) *
               std::sqrt(truth_var.channel(c)[static_cast<size_t>(i)]);
    }
    flux_var += sigma * sigma;
  }
  ASSERT_GT(true_flux, 0.0);
  const double dark_below = kDarkCell * true_flux / covered;
  double dark_gain = 0;
  for (int64_t i = 0; i < truth.samples(); ++i) {
    const double t = truth.channel(0)[static_cast<size_t>(i)];
    if (r.coverage[static_cast<size_t>(i)] && t < dark_below) dark_gain += r.radiance.channel(0)[static_cast<size_t>(i)] - t;
  }
  const double truth_flux_noise = std::sqrt(flux_var) / true_flux;
  std::cout << "spheres, depth: flux " << flux / true_flux << " of the truth's (its noise " << truth_flux_noise
            << "), dark cells gain " << dark_gain / true_flux << " of it\n";
  // The truth's own flux noise (0.0013) is below a fifth of the excess caught.
  ASSERT_LT(5 * truth_flux_noise, kFluxExcessBefore);
  EXPECT_LT(flux / true_flux, kMaxFluxRatio);
  EXPECT_LT(dark_gain / true_flux, kMaxDarkGain);
}

// The sweep's cameras: as asked, or the automatic choice, and what a
// resample reports it used.
TEST(DepthSweep, CamerasPerSweepAsAskedOrAutomatic) {
  ResampleOptions o;
  EXPECT_EQ(DepthSweepCameras(o.depth_sweep_cameras), kAutomaticSweepCameras);
  o.depth_sweep_cameras = 4;
  EXPECT_EQ(DepthSweepCameras(o.depth_sweep_cameras), 4);

  const fs::path dir = SimulatedCapture(UniformSpec(false), kPositions);
  ResampleOptions options;
  options.depth_sweep_cameras = 5;
  const ResampledLightField r = ResampleCapture(dir, "opening", Method::kDepthInterpolation, options);
  EXPECT_EQ(r.summary.depth_sweep_cameras, 5);
  EXPECT_GT(r.summary.camera_spacing_deg, 0.0);
  const ResampledLightField automatic = ResampleCapture(dir, "opening", Method::kDepthInterpolation);
  EXPECT_EQ(automatic.summary.depth_sweep_cameras, kAutomaticSweepCameras);
}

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

// ResampleOptions::cell_mask: the marked cells are the whole resampling's,
// bit for bit, for every method but splat (the depth sweep's fill is off: it
// may take a layer from a cell left out, the documented exception); the
// others are left zero and uncovered, and counted so.
TEST(Resample, ACellMaskResamplesTheMarkedCellsAsTheWholeGridDoes) {
  const SceneCase s = Scene("lamp");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const GridShape& g = kGrid;
  // A scattered mask: every third cell along a diagonal of (u, k, l), so
  // that marked and unmarked cells neighbour each other on every axis.
  std::vector<uint8_t> mask(static_cast<size_t>(g.samples()), 0);
  for (int l = 0; l < g.nl(); ++l)
    for (int k = 0; k < g.nk(); ++k)
      for (int v = 0; v < g.nv(); ++v)
        for (int u = 0; u < g.nu(); ++u) mask[static_cast<size_t>(g.Index(u, v, k, l))] = (u + k + l) % 3 != 0;
  for (Method method : {Method::kNearestCamera, Method::kDirectionInterpolation, Method::kDepthInterpolation}) {
    ResampleOptions all;
    all.depth_fill = false;
    all.spatial_subsamples_per_axis = 4;  // the depth sweep's propagation from head points, as the pipeline runs it
    ResampleOptions some = all;
    some.cell_mask = mask;
    const ResampledLightField a = ResampleCapture(dir, s.patch, method, all);
    const ResampledLightField b = ResampleCapture(dir, s.patch, method, some);
    int64_t marked_covered = 0, mismatched = 0, unmarked_set = 0;
    for (int64_t i = 0; i < g.samples(); ++i) {
      const size_t j = static_cast<size_t>(i);
      if (!mask[j]) {
        unmarked_set += b.coverage[j] != 0 || b.radiance.data()[j] != 0.0f || b.noise_variance.data()[j] != 0.0f;
        continue;
      }
      marked_covered += a.coverage[j];
      mismatched += a.coverage[j] != b.coverage[j] || a.radiance.data()[j] != b.radiance.data()[j] ||
                    a.noise_variance.data()[j] != b.noise_variance.data()[j];
    }
    EXPECT_GT(marked_covered, g.samples() / 4) << MethodName(method);
    EXPECT_EQ(mismatched, 0) << MethodName(method);
    EXPECT_EQ(unmarked_set, 0) << MethodName(method);
    EXPECT_EQ(b.summary.covered_cells + b.summary.uncovered_cells, a.summary.covered_cells + a.summary.uncovered_cells)
        << MethodName(method);
    EXPECT_EQ(b.summary.covered_cells, marked_covered) << MethodName(method);
  }
}

// A camera missing from the ring: the lowest ring's first camera left out of
// the calibration. The hull recedes where it stood and the triangles across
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
    // The gap reaches about 9 degrees inwards from the lowest ring, less than
    // half of any 8^4 direction cell there: the mask may stay as it was, but
    // it can only lose cells.
    EXPECT_LE(missing.summary.covered_cells, full.summary.covered_cells) << MethodName(method);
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
namespace nfp::resample {
namespace {

// Relative RMS over the covered cells whose truth is within [lo, hi).
// With `reach` > 0, a cell counts only if every cell within `reach` steps
// on each of the four axes has its truth within [lo, hi) as well.
double RelativeRmsWhere(const LightField& r, const LightField& truth, const std::vector<uint8_t>& coverage, double lo,
                        double hi, int64_t* cells = nullptr, int reach = 0) {
  const GridShape& g = truth.shape();
  std::vector<uint8_t> mask(coverage.size(), 0);
  int64_t n = 0;
  for (int l = 0; l < g.nl(); ++l) {
    for (int k = 0; k < g.nk(); ++k) {
      for (int v = 0; v < g.nv(); ++v) {
        for (int u = 0; u < g.nu(); ++u) {
          const size_t i = static_cast<size_t>(g.Index(u, v, k, l));
          bool in = coverage[i];
          for (int dl = -reach; dl <= reach && in; ++dl) {
            for (int dk = -reach; dk <= reach && in; ++dk) {
              for (int dv = -reach; dv <= reach && in; ++dv) {
                for (int du = -reach; du <= reach && in; ++du) {
                  const double t = truth.at(std::clamp(u + du, 0, g.nu() - 1), std::clamp(v + dv, 0, g.nv() - 1),
                                            std::clamp(k + dk, 0, g.nk() - 1), std::clamp(l + dl, 0, g.nl() - 1));
                  in = t >= lo && t < hi;
                }
              }
            }
          }
          mask[i] = in;
          n += in;
        }
      }
    }
  }
  if (cells) *cells = n;
  return RelativeRms(r, truth, mask);
}

// A dynamic range of 1e6 in one scene (a 1e6 cd/m^2 sphere in front of a
// 1 cd/m^2 panel), behind a five-frame x32 bracket: 12 bits cover about 3.5
// decades per frame, the bracket 6 more. Where the error goes: the dim cells
// (L < 10) carry image noise and the interpolation error of a flat field;
// the bright cells (L > 1e4, cut by the sphere's silhouette) carry the
// silhouette's interpolation error, as in the spheres scene, and the truth's
// own sampling noise there. Without the bracket the long frame saturates on
// the sphere (the bright cells lose their cameras) and the short frame
// leaves the panel in the read noise.
TEST(DynamicRange, ABracketMeasuresOneMillionToOne) {
  constexpr double kMaxDimRelativeRms = 0.05;     // measured 0.013 (interpolate)
  constexpr int kDimReach = 1;  // dim: no bright cell within one step on any axis
  constexpr double kMaxBrightRelativeRms = 0.60;  // measured 0.45: a silhouette at 8 cells across the disk
  const CaptureSpec spec{.name = "dynamic_range",
                         .scene = TestScene("dynamic_range").string(),
                         .edits = {{"luminance_s: [0.0005, 0.004, 0.032]",
                                    "luminance_s: [3e-6, 9.6e-5, 3.072e-3, 0.098304, 3.145728]"}},
                         .truth_first_samples = 256};
  const fs::path dir = SimulatedCapture(spec, kPositions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  const LightField truth = TruthFor(dir, "opening", 1);
  ResampleOptions options;
  options.grid = kGrid;
  const ResampledLightField r = Resample(m, cal, m.FindPatch("opening"), options);
  int64_t dim_cells = 0, bright_cells = 0;
  const double dim = RelativeRmsWhere(r.radiance, truth, r.coverage, 0.0, 10.0, &dim_cells, kDimReach);
  // The dim cells beside the sphere in any of the four axes take the
  // silhouette's error: there a 1e-4 share of a bright camera's lookup is 100
  // times the panel.
  RecordProperty("dim_beside_bright_relative_rms", std::to_string(RelativeRmsWhere(r.radiance, truth, r.coverage, 0.0, 10.0)));
  const double bright = RelativeRmsWhere(r.radiance, truth, r.coverage, 1e4, 1e9, &bright_cells);
  RecordProperty("dim_relative_rms", std::to_string(dim));
  RecordProperty("bright_relative_rms", std::to_string(bright));
  std::cout << "bracket: dim " << dim << " (" << dim_cells << " cells), bright " << bright << " (" << bright_cells
            << " cells), saturated px " << r.summary.saturated_px << "\n";
  ASSERT_GT(dim_cells, 100);
  ASSERT_GT(bright_cells, 10);
  EXPECT_LE(dim, kMaxDimRelativeRms);
  EXPECT_LE(bright, kMaxBrightRelativeRms);
  EXPECT_EQ(r.summary.saturated_px, 0);

  // The same capture with one frame of the bracket: the longest.
  acquisition::CaptureManifest long_only = m;
  for (auto& p : long_only.positions) p.luminance = {p.luminance.back()};
  const ResampledLightField l = Resample(long_only, cal, long_only.FindPatch("opening"), options);
  EXPECT_GT(l.summary.saturated_px, 0);
  const double l_dim = RelativeRmsWhere(l.radiance, truth, l.coverage, 0.0, 10.0, nullptr, kDimReach);
  const double l_bright = RelativeRmsWhere(l.radiance, truth, r.coverage, 1e4, 1e9);
  std::cout << "long frame only: dim " << l_dim << ", bright " << l_bright << ", saturated px " << l.summary.saturated_px
            << "\n";
  EXPECT_LE(l_dim, kMaxDimRelativeRms);
  EXPECT_GT(l_bright, 0.9);  // the sphere is seen only where no camera is saturated: mostly not at all
  // The shortest: the panel's 1 cd/m^2 is 450 times fewer electrons than the read noise allows for.
  acquisition::CaptureManifest short_only = m;
  for (auto& p : short_only.positions) p.luminance = {p.luminance.front()};
  const ResampledLightField sh = Resample(short_only, cal, short_only.FindPatch("opening"), options);
  const double s_dim = RelativeRmsWhere(sh.radiance, truth, sh.coverage, 0.0, 10.0, nullptr, kDimReach);
  std::cout << "short frame only: dim " << s_dim << "\n";
  EXPECT_GT(s_dim, 5 * dim);
}

// The calibration's share of the uncertainty: draws from a stated covariance
// (0.05 px on fx, fy, cx, cy; 20 urad and 20 um on every pose). It is
// positive where cells are covered, zero where not, and grows as the
// covariance does: doubling every sigma quadruples the variance in the
// linear regime (same seed, same normal draws: exactly 4 but for the
// resampler's non-linearity at triangle switches). At ten times these
// sigmas the ratio falls to 1.6: a 0.5 px shift moves lookups across the
// lamp's 1 mm louver blades (a sixth of a pixel here), far from linear.
// The lamp at the default bracket (shortest frame 0.5 ms: about 133000 cd/m^2
// at full well) saturates no pixel: nothing in it is brighter than its tubes
// (~15000 cd/m^2). Path-tracing fireflies of light sampling next to the tubes
// (10^6 cd/m^2 single samples on the back plate) used to saturate a few per
// thousand pixels of the opening; the resampler drops a saturated camera at
// that point, so the captured flux came out 3-4 % low against the truth.
TEST(Saturation, TheLampAtTheDefaultBracketSaturatesNoPixel) {
  const SceneCase s = Scene("lamp");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const ResampledLightField r = ResampleCapture(dir, s.patch, Method::kDirectionInterpolation);
  const LightField truth = TruthFor(dir, s.patch, r.radiance.channels());
  double sum_r = 0, sum_t = 0;
  for (int64_t i = 0; i < truth.samples(); ++i) {
    if (!r.coverage[static_cast<size_t>(i)]) continue;
    sum_r += r.radiance.channel(0)[static_cast<size_t>(i)];
    sum_t += truth.channel(0)[static_cast<size_t>(i)];
  }
  RecordProperty("covered_flux_ratio", std::to_string(sum_r / sum_t));
  std::cout << "lamp: saturated px " << r.summary.saturated_px << ", covered flux ratio " << sum_r / sum_t << "\n";
  EXPECT_EQ(r.summary.saturated_px, 0);
}

TEST(CalibrationUncertainty, DrawsFromTheCovarianceScaleWithIt) {
  constexpr double kQuadrupleTolerance = 0.25;  // relative, on the mean variance
  const SceneCase s = Scene("lamp");
  const fs::path dir = SimulatedCapture(s.spec, s.positions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  auto with_sigma = [&](double scale) {
    calibration::Calibration c = TrueCalibration(dir);
    c.global_names = {"fx", "fy", "cx", "cy"};
    c.global_covariance = Eigen::MatrixXd::Identity(4, 4) * (0.05 * scale) * (0.05 * scale);
    Eigen::Matrix<double, 6, 6> pose = Eigen::Matrix<double, 6, 6>::Identity() * (2e-5 * scale) * (2e-5 * scale);
    c.pose_covariance.assign(c.positions.size(), pose);
    c.pose_global_covariance.assign(c.positions.size(), Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, 4));
    return c;
  };
  ResampleOptions options;
  options.grid = kGrid;
  options.calibration_draws = 4;
  const Patch& patch = m.FindPatch(s.patch);
  const ResampledLightField a = Resample(m, with_sigma(1), patch, options);
  const ResampledLightField b = Resample(m, with_sigma(2), patch, options);
  double mean_a = 0, mean_b = 0;
  int64_t positive = 0, covered = 0;
  for (size_t i = 0; i < a.coverage.size(); ++i) {
    const double va = a.calibration_variance.channel(0)[i];
    if (!a.coverage[i]) {
      ASSERT_EQ(va, 0.0f);
      continue;
    }
    ++covered;
    positive += va > 0;
    mean_a += va;
    mean_b += b.calibration_variance.channel(0)[i];
  }
  EXPECT_GT(positive, covered * 9 / 10);
  RecordProperty("variance_ratio", std::to_string(mean_b / mean_a));
  EXPECT_NEAR(mean_b / mean_a, 4.0, 4.0 * kQuadrupleTolerance);
  // Without draws there is no calibration share.
  options.calibration_draws = 0;
  const ResampledLightField none = Resample(m, with_sigma(1), patch, options);
  EXPECT_EQ(none.calibration_variance.Rms(), 0.0);
  EXPECT_EQ(none.radiance.data(), a.radiance.data());  // the estimate itself does not move
}

// Bad frames inside a capture: Resample throws nfp::Error naming the file.
TEST(BadFrames, ErrorsNameTheFile) {
  for (bool exr : {false, true}) {
    const CaptureSpec spec = UniformSpec(exr);
    const fs::path original = SimulatedCapture(spec, kPositions);
    const fs::path dir = testing::TestRoot() / (spec.name + "_damaged");
    fs::remove_all(dir);
    fs::copy(original, dir, fs::copy_options::recursive);
    const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
    const calibration::Calibration cal = TrueCalibration(dir);
    ResampleOptions options;
    options.grid = kGrid;
    const fs::path frame = m.positions[3].luminance[0].path;
    const std::string good = ReadFile(frame, 1 << 24);
    auto expect_error = [&](const std::string& what) {
      try {
        Resample(m, cal, m.FindPatch("opening"), options);
        ADD_FAILURE() << "accepted " << what;
      } catch (const Error& e) {
        EXPECT_EQ(e.info().file, frame.string()) << what << ": " << e.what();
      }
    };
    WriteFileAtomic(frame, good.substr(0, good.size() / 3));
    expect_error("a truncated frame");
    fs::remove(frame);
    expect_error("a missing frame");
    const int channels = exr ? 3 : 1;
    std::vector<float> small(80 * 60 * channels, 100.0f);
    if (exr) {
      io::WriteImage(frame, small.data(), 80, 60, channels, false);
    } else {
      std::vector<uint16_t> px(80 * 60, 1000);
      io::WritePng16(frame, px.data(), 80, 60, 1);
    }
    expect_error("a frame of the wrong size");
    if (exr) {
      std::vector<float> nan(160 * 120 * channels, 100.0f);
      nan[500] = std::numeric_limits<float>::quiet_NaN();
      io::WriteImage(frame, nan.data(), 160, 120, channels, false);
      expect_error("a NaN pixel");
    }
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace nfp::resample
namespace nfp::resample {
namespace {

TEST(Options, BadOptionsAndCalibrationsAreErrorsNamingTheField) {
  auto field_of = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return e.info().field;
    }
    return std::string("(accepted)");
  };
  ResampleOptions o;
  o.subsamples_per_axis = 0;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "subsamples_per_axis");
  o = {};
  o.grid = GridShape{{3, 4, 4, 4}};
  EXPECT_EQ(field_of([&] { o.Validate(); }), "grid.nu");
  o = {};
  o.calibration_draws = -1;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "calibration_draws");
  o = {};
  o.threads = -2;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "threads");
  o = {};
  o.depth_max_m = -0.1;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "depth_max_m");
  o = {};
  o.depth_max_layers = 1;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "depth_max_layers");
  for (double bad : {0.0, kMinLayerParallaxPx / 2, kMaxLayerParallaxPx * 2, std::nan("")}) {
    o = {};
    o.depth_layer_parallax_px = bad;
    EXPECT_EQ(field_of([&] { o.Validate(); }), "depth_layer_parallax_px") << bad;
  }
  for (int bad : {-1, 1, 2, kMaxDepthSweepCameras + 1}) {
    o = {};
    o.depth_sweep_cameras = bad;
    EXPECT_EQ(field_of([&] { o.Validate(); }), "depth_sweep_cameras") << bad;
  }
  o = {};
  o.spatial_subsamples_per_axis = 9;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "spatial_subsamples_per_axis");
  for (int bad : {0, 9}) {
    o = {};
    o.grazing_subsamples_per_axis = bad;
    EXPECT_EQ(field_of([&] { o.Validate(); }), "grazing_subsamples_per_axis") << bad;
  }
  o = {};
  o.cell_mask.assign(7, 1);
  EXPECT_EQ(field_of([&] { o.Validate(); }), "cell_mask");
  o.cell_mask.assign(static_cast<size_t>(o.grid.samples()), 1);
  EXPECT_EQ(field_of([&] { o.Validate(); }), "(accepted)");
  o.method = Method::kSplat;
  EXPECT_EQ(field_of([&] { o.Validate(); }), "method");
  EXPECT_EQ(field_of([] { ParseMethod("bilinear"); }), "method");
  EXPECT_EQ(ParseMethod("splat"), Method::kSplat);
  EXPECT_EQ(ParseMethod("depth"), Method::kDepthInterpolation);

  const fs::path dir = SimulatedCapture(UniformSpec(false), kPositions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  ResampleOptions options;
  options.grid = GridShape{{2, 2, 4, 4}};
  calibration::Calibration short_one = TrueCalibration(dir);
  short_one.positions.pop_back();
  EXPECT_EQ(field_of([&] { Resample(m, short_one, m.patches[0], options); }), "calibration.positions");
  calibration::Calibration none_used = TrueCalibration(dir);
  for (auto& p : none_used.positions) p.used = false;
  EXPECT_EQ(field_of([&] { Resample(m, none_used, m.patches[0], options); }), "calibration.positions");
  options.calibration_draws = 2;  // the true calibration has no covariance to draw from
  EXPECT_EQ(field_of([&] { Resample(m, TrueCalibration(dir), m.patches[0], options); }), "covariance");
}

}  // namespace
}  // namespace nfp::resample
