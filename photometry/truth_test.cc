// The exported far field against the simulator's own, computed from the
// scene: the spheres scene (emitters only, so the tracer is deterministic
// per ray and the truth has no path-tracing noise).
#include <gtest/gtest.h>

#include <cmath>

#include "nfp/acquisition/light_field.h"
#include "nfp/codec/photometry.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/intensity.h"
#include "nfp/photometry/truth.h"

namespace nfp::photometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(FarFieldTruth, SpheresTableMatchesTheScene) {
  const acquisition::Scene scene = acquisition::LoadScene(std::string(NFP_SOURCE_DIR) + "/configs/scenes/spheres.yaml");
  const Patch& patch = scene.patches.at(0);
  acquisition::TruthOptions truth;
  truth.first_samples = 16;
  truth.target_relative_noise = 0.0;
  truth.threads = 2;
  const LightField field = acquisition::TrueLightField(scene, patch, MakeGridShape(16, 16, 32, 32), truth);
  codec::EncodeOptions options;
  options.patch = patch;
  const auto wlf = codec::CompressedLightField::Encode(field, options);
  const codec::CompressedLightField* patches[] = {&wlf};
  const std::string names[] = {"spheres.wlf"};
  const IntensityTable table = FarFieldTable(patches, names, AngleGrid{}, PhotometricFrame{});

  // Truth at every 15 degrees of C and 10 of gamma up to 80.
  std::vector<Eigen::Vector3d> directions;
  std::vector<double> exported;
  const PhotometricFrame frame;
  for (double c = 0; c < 360; c += 15)
    for (double g = 0; g <= 80; g += 10) {
      directions.push_back(frame.Direction(c, g));
      exported.push_back(table.Interpolate(c, g));
    }
  TruthSampling sampling;
  sampling.strata_per_axis = 48;
  sampling.threads = 2;
  const std::vector<double> truth_cd = TrueIntensity(scene, {&patch, 1}, directions, sampling);
  double sum_sq = 0.0, sum_sq_err = 0.0;
  for (size_t i = 0; i < truth_cd.size(); ++i) {
    sum_sq += truth_cd[i] * truth_cd[i];
    sum_sq_err += std::pow(exported[i] - truth_cd[i], 2);
  }
  const double relative_rms = std::sqrt(sum_sq_err / sum_sq);
  RecordProperty("relative_rms", std::to_string(relative_rms));
  // The light field's 32^2 direction cells (3.6 degrees wide at the nadir)
  // blur the spheres' edges; measured 1.7 % RMS here. 3 %: the issue's
  // target for the near field at 1x, which the far field must meet too.
  EXPECT_LT(relative_rms, 0.03);

  // Flux: the table against the .wlf (its quadrature and interpolation
  // error; measured +0.28 %) and against the scene's own flux, by 512^2
  // jittered strata (the spheres' edges make single samples vary by about
  // their mean, so its noise is about 0.3 %).
  const double wlf_flux = codec::TotalFlux(wlf).luminous_lm;
  const double table_flux = TableFlux(table);
  sampling.strata_per_axis = 512;
  const double true_flux = TrueFlux(scene, {&patch, 1}, sampling);
  RecordProperty("flux", std::to_string(wlf_flux) + " " + std::to_string(table_flux) + " " + std::to_string(true_flux));
  EXPECT_NEAR(table_flux, wlf_flux, 0.005 * wlf_flux);
  EXPECT_NEAR(table_flux, true_flux, 0.01 * true_flux);
  (void)kPi;

  // Illuminance on planes below the patch at 0.25x and 1x its size (0.3 m),
  // 8 x 8 receivers over (size + 2 distance)^2, against the tracer's.
  const NearFieldIlluminance near_field(patches, names);
  const FarFieldIntensity far_field(patches, names);
  sampling.strata_per_axis = 48;
  for (double multiple : {0.25, 1.0}) {
    const double distance = multiple * 0.3;
    ReceiverPlane plane;
    plane.width_m = plane.height_m = 0.3 + 2 * distance;
    plane.origin = {-plane.width_m / 2, -plane.height_m / 2, -distance};
    plane.nx = plane.ny = 8;
    const std::vector<Eigen::Vector3d> points = plane.Points();
    std::vector<Eigen::Vector3d> normals(points.size(), plane.normal());
    const std::vector<double> truth_lx = TrueIlluminance(scene, {&patch, 1}, points, normals, sampling);
    const std::vector<double> wlf_lx = near_field.At(points, plane.normal());
    double sq = 0, sq_near = 0, sq_far = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      const double far = InverseSquareIlluminance(far_field, Eigen::Vector3d::Zero(), points[i], plane.normal());
      sq += truth_lx[i] * truth_lx[i];
      sq_near += std::pow(wlf_lx[i] - truth_lx[i], 2);
      sq_far += std::pow(far - truth_lx[i], 2);
    }
    const double near_rms = std::sqrt(sq_near / sq), far_rms = std::sqrt(sq_far / sq);
    RecordProperty("illuminance_" + std::to_string(multiple), std::to_string(near_rms) + " " + std::to_string(far_rms));
    // The targets: 5 % RMS at 0.25x, 3 % at 1x (measured: see
    // docs/photometry.md); the inverse-square law is far off at 0.25x.
    EXPECT_LT(near_rms, multiple < 1 ? 0.05 : 0.03) << multiple;
    if (multiple < 1) {
      EXPECT_GT(far_rms, 4 * near_rms);
    }
  }
}

}  // namespace
}  // namespace nfp::photometry
