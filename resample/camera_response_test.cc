// The photometric calibration against truth (issue 14, part 3): the uniform
// test scene (1000 cd/m^2 through the lamp's opening, a closed-form light
// field) photographed by the small test rig with one camera defect at a
// time, each with the calibration frames that remove it. With the
// correction on, the error against the closed form returns to the clean
// camera's (image noise); with it off, the error the defect causes is
// measured and printed. Small captures (160 x 120 px, 40 positions): seconds.
#include "nfp/resample/camera_response.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/resample/photometry.h"
#include "nfp/resample/resample.h"
#include "resample/test_captures.h"

namespace nfp::resample {
namespace {

namespace fs = std::filesystem;
using testing::CaptureSpec;
using testing::RelativeRms;
using testing::SimulatedCapture;
using testing::TrueCalibration;

constexpr int kPositions = 40;
const GridShape kGrid{{8, 8, 8, 8}};
constexpr double kStatedResponsivity = 150;  // sim_rigs/default.yaml

// A two-frame bracket (so the linearity check has a pair): 1200 and 4800
// electrons on axis, well below the 10500 e well.
const testing::RigEdit kBracket{"luminance_s: [0.0005, 0.004, 0.032]", "luminance_s: [0.008, 0.032]"};

// The uniform scene with `defects` and `frames` (rig file sections, flow YAML).
CaptureSpec Spec(const std::string& name, const std::string& defects, const std::string& frames) {
  std::string extra;
  if (!defects.empty()) extra += "defects: " + defects + "\n";
  if (!frames.empty()) extra += "calibration_frames: " + frames + "\n";
  return {.name = name,
          .scene = (fs::path(NFP_RESAMPLE_TESTDATA) / "uniform.yaml").string(),
          .edits = {kBracket, {"exposures:", extra + "exposures:"}}};
}

const char* kDarkDefects = "{dark_current_e_per_s: 20000, dark_current_fpn_rel: 0.5, offset_fpn_dn: 8}";
const char* kFlatDefects = "{vignetting_v1: -0.25, prnu_rel: 0.02, dust: {count: 6, radius_px: 5, depth: 0.4}}";
const char* kFlatFrames = "{flat: {luminance_cd_m2: 1000, exposure_s: 0.03, frames_averaged: 16}}";
const char* kReferenceFrames =
    "{reference: {luminance_cd_m2: 1000, uncertainty_rel: 0.005, exposure_s: 0.03, size_px: 24}}";
constexpr double kResponsivityError = 0.08;

struct Measured {
  double relative_rms = 0;  // against the closed form, covered cells
  double z_rms = 0;         // residuals over the predicted noise: 1 when the uncertainty is right
};

Measured Measure(const fs::path& dir, const ResponseCorrections& corrections = {}) {
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  ResampleOptions options;
  options.method = Method::kDirectionInterpolation;
  options.grid = kGrid;
  options.response_corrections = corrections;
  const ResampledLightField r = Resample(m, TrueCalibration(dir), m.FindPatch("opening"), options);
  const LightField truth = testing::UniformTruth(kGrid);
  Measured out;
  out.relative_rms = RelativeRms(r.radiance, truth, r.coverage);
  double z2 = 0;
  int n = 0;
  for (int64_t i = 0; i < truth.samples(); ++i) {
    if (!r.coverage[static_cast<size_t>(i)]) continue;
    const double d = r.radiance.channel(0)[static_cast<size_t>(i)] - truth.channel(0)[static_cast<size_t>(i)];
    z2 += d * d / r.noise_variance.channel(0)[static_cast<size_t>(i)];
    ++n;
  }
  out.z_rms = std::sqrt(z2 / n);
  return out;
}

const Measured& Clean() {
  static const Measured clean = Measure(SimulatedCapture(Spec("pc_clean", "", ""), kPositions));
  return clean;
}

// A corrected capture's error may exceed the clean camera's by what the
// defect adds to the noise (dark current's shot noise: sqrt(1 + 640 / 4800)
// = 1.065 at the long exposure; the calibration frames' own noise, a few
// per cent more) and by chance (300-odd cells, correlated: 0.15): 25 %.
constexpr double kReturnTolerance = 0.25;
// The residuals over the predicted noise: unit RMS within the Uniform
// test's tolerance for interpolation (resample_test.cc).
constexpr double kUnitRmsTolerance = 0.15;

void ExpectCorrected(const std::string& what, const Measured& on, const Measured& off) {
  const Measured& clean = Clean();
  std::cout << what << ": relative RMS clean " << clean.relative_rms << ", corrected " << on.relative_rms
            << ", uncorrected " << off.relative_rms << " (z RMS " << on.z_rms << ")\n";
  ::testing::Test::RecordProperty(what + "_clean", std::to_string(clean.relative_rms));
  ::testing::Test::RecordProperty(what + "_corrected", std::to_string(on.relative_rms));
  ::testing::Test::RecordProperty(what + "_uncorrected", std::to_string(off.relative_rms));
  EXPECT_LE(on.relative_rms, clean.relative_rms * (1 + kReturnTolerance)) << what;
  EXPECT_NEAR(on.z_rms, 1.0, kUnitRmsTolerance) << what;
  // The defect is far above the noise when not corrected.
  EXPECT_GT(off.relative_rms, 5 * clean.relative_rms) << what;
}

TEST(CameraResponse, ACleanCaptureIsAtImageNoise) {
  EXPECT_LE(Clean().relative_rms, 0.006);  // resample_test's Uniform bound
  EXPECT_NEAR(Clean().z_rms, 1.0, kUnitRmsTolerance);
}

TEST(CameraResponse, DarksPerExposureRemoveDarkCurrentAndOffsets) {
  const fs::path dir = SimulatedCapture(Spec("pc_dark", kDarkDefects, "{darks_per_exposure: 8}"), kPositions);
  ExpectCorrected("dark_per_exposure", Measure(dir), Measure(dir, {.darks = false}));
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const CameraResponse response(m, TrueCalibration(dir).camera);
  EXPECT_EQ(response.summary().dark_frames, 16);
  // 20000 e/s x 0.032 s / 2.6 e/DN = 246 DN on average above black (the FPN averages out).
  EXPECT_NEAR(response.summary().dark_mean_above_black_dn, 20000 * 0.032 / 2.6, 5.0);
}

TEST(CameraResponse, DarksOfOtherExposuresServeThroughTheLinearModel) {
  const fs::path dir = SimulatedCapture(
      Spec("pc_dark_model", kDarkDefects, "{darks_per_exposure: 8, dark_exposures_s: [0.004, 0.064]}"), kPositions);
  ExpectCorrected("dark_model", Measure(dir), Measure(dir, {.darks = false}));
}

TEST(CameraResponse, AFlatFieldRemovesVignettingDustAndPrnu) {
  const fs::path dir = SimulatedCapture(Spec("pc_flat", kFlatDefects, kFlatFrames), kPositions);
  ExpectCorrected("flat", Measure(dir), Measure(dir, {.flat = false}));
}

TEST(CameraResponse, AResponseCurveLinearisesTheCamera) {
  const fs::path dir = SimulatedCapture(Spec("pc_nonlinear", "{nonlinearity: 0.1}", "{response_curve: true}"), kPositions);
  ExpectCorrected("response", Measure(dir), Measure(dir, {.response = false}));
}

TEST(CameraResponse, ALuminanceReferenceMeasuresTheResponsivity) {
  const fs::path dir = SimulatedCapture(
      Spec("pc_reference", "{responsivity_error_rel: 0.08}", kReferenceFrames), kPositions);
  ExpectCorrected("reference", Measure(dir), Measure(dir, {.reference = false}));
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const CameraResponse response(m, TrueCalibration(dir).camera);
  const CameraResponseSummary& s = response.summary();
  EXPECT_EQ(s.scale_source, "luminance reference");
  // The stated luminance is the simulator's true one, so the measured
  // responsivity errs by the reference frame's noise alone: within 3 sigma.
  const double truth = kStatedResponsivity * (1 + kResponsivityError);
  EXPECT_NEAR(s.responsivity / truth, 1.0, 3 * s.reference_statistical_rel);
  EXPECT_GT(s.reference_statistical_rel, 0.0);
  EXPECT_NEAR(s.responsivity_uncertainty_rel, std::hypot(0.005, s.reference_statistical_rel), 1e-12);
}

// Every defect at once, every calibration frame: the lab's case.
TEST(CameraResponse, AllDefectsAtOnceAreRemoved) {
  const std::string defects =
      "{dark_current_e_per_s: 20000, dark_current_fpn_rel: 0.5, offset_fpn_dn: 8, vignetting_v1: -0.25, "
      "prnu_rel: 0.02, dust: {count: 6, radius_px: 5, depth: 0.4}, nonlinearity: 0.1, responsivity_error_rel: 0.08}";
  const std::string frames =
      "{darks_per_exposure: 8, dark_exposures_s: [0.008, 0.03, 0.032], response_curve: true, "
      "flat: {luminance_cd_m2: 1000, exposure_s: 0.03, frames_averaged: 16}, "
      "reference: {luminance_cd_m2: 1000, uncertainty_rel: 0.005, exposure_s: 0.03, size_px: 24}}";
  const fs::path dir = SimulatedCapture(Spec("pc_all", defects, frames), kPositions);
  ExpectCorrected("all", Measure(dir),
                  Measure(dir, {.darks = false, .flat = false, .response = false, .reference = false}));
}

TEST(Linearity, ALinearCameraPassesTheCheck) {
  const fs::path dir = SimulatedCapture(Spec("pc_clean", "", ""), kPositions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const Photometry photometry(m, TrueCalibration(dir).camera);
  const LinearityCheck check = CheckLinearity(m, photometry);
  std::cout << "linear camera: departure " << check.max_departure << " over " << check.pixels << " pixels\n";
  EXPECT_GT(check.pixels, 10000);
  EXPECT_TRUE(check.linear) << check.max_departure;
}

TEST(Linearity, ANonLinearCameraIsReportedAndItsCurveCorrectsIt) {
  const fs::path dir = SimulatedCapture(Spec("pc_nonlinear", "{nonlinearity: 0.1}", "{response_curve: true}"), kPositions);
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(dir);
  const calibration::Calibration cal = TrueCalibration(dir);
  const LinearityCheck raw = CheckLinearity(m, Photometry(m, cal.camera, {.response = false}));
  const LinearityCheck corrected = CheckLinearity(m, Photometry(m, cal.camera));
  std::cout << "non-linear camera: departure " << raw.max_departure << " uncorrected, " << corrected.max_departure
            << " through its curve\n";
  // raw = lin (1 - 0.1 lin / 4095): about 1 - 0.1 x 0.75 x 1900 / 4095 = 0.965 between the frames on axis.
  EXPECT_FALSE(raw.linear);
  EXPECT_GT(raw.max_departure, 0.02);
  EXPECT_TRUE(corrected.linear) << corrected.max_departure;
}

}  // namespace
}  // namespace nfp::resample
