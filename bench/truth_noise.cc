// The true light field's noise, measured (scripts/truth_noise.py, issue 11).
//
//   truth_noise trace SCENE N OUT [first max target seed threads]
//       traces the truth of SCENE's first patch on an N^4 grid into OUT.npy and
//       OUT_noise_variance.npy; prints its time and estimated noise
//   truth_noise compare CANDIDATE.npy REFERENCE.npy [CANDIDATE_noise_variance.npy]
//       prints the candidate's relative RMS difference from the reference on
//       its own grid and box-averaged to the pipeline's 16x16x32x32 (both
//       relative to the reference's RMS), and the estimated noise beside it
//
//   truth_noise frame SCENE RIG POSITION
//       renders lamp-on frame POSITION of RIG (its luminance sub-sampling,
//       SimulateOptions' default) twice, with two seeds, and compares each
//       pixel's path-tracing variance, (Y1 - Y2)^2 / 2, with the sensor's
//       (shot, read and quantisation noise, sensor.h) at the longest exposure
//       of the bracket that does not fill the well, in radiance units; over
//       the pixels that see the luminaire (Y above 1 % of the frame's
//       maximum): the median and the RMS-weighted ratio of the two variances
//       and the share of pixels where the tracer's exceeds the sensor's
//
// Output is one line of key=value pairs, for the script to parse.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <algorithm>
#include <vector>

#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/render.h"
#include "nfp/acquisition/rig.h"
#include "nfp/acquisition/sensor.h"
#include "nfp/acquisition/tracer.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/error.h"
#include "nfp/io/npy.h"
#include "nfp/pipeline/error_budget.h"

namespace nfp {
namespace {

const GridShape kPipelineGrid = MakeGridShape(16, 16, 32, 32);

double NoiseRelativeRms(const LightField& variance, double rms) {
  return rms > 0 ? pipeline::RmsOfVariance(variance) / rms : 0.0;
}

int Trace(int argc, char** argv) {
  const acquisition::Scene scene = acquisition::LoadScene(std::string(NFP_SCENES_DIR) + "/" + argv[2] + ".yaml");
  const int size = std::atoi(argv[3]);
  const std::string out = argv[4];
  acquisition::TruthOptions options;
  if (argc > 5) options.first_samples = std::atoi(argv[5]);
  if (argc > 6) options.max_samples = std::atoi(argv[6]);
  if (argc > 7) options.target_relative_noise = std::atof(argv[7]);
  if (argc > 8) options.seed = std::strtoull(argv[8], nullptr, 10);
  if (argc > 9) options.threads = std::atoi(argv[9]);
  acquisition::TruthSummary s;
  const acquisition::TruthField f = acquisition::TrueLightFieldWithNoise(
      scene, scene.patches[0], MakeGridShape(size, size, size, size), options, {}, &s);
  io::WriteLightFieldNpy(out + ".npy", f.radiance);
  io::WriteLightFieldNpy(out + "_noise_variance.npy", f.noise_variance);
  const LightField on_grid = pipeline::TruthOnGrid(f.radiance, kPipelineGrid, 3, out);
  const LightField var_on_grid = pipeline::TruthNoiseOnGrid(f.noise_variance, kPipelineGrid, 3, out);
  std::printf("seconds=%.2f samples=%llu samples_per_cell=%.2f cells_refined=%lld cells_at_max=%lld "
              "noise_truth_grid=%.5f noise_pipeline_grid=%.5f\n",
              s.seconds, static_cast<unsigned long long>(s.samples),
              double(s.samples) / double(f.radiance.samples()), static_cast<long long>(s.cells_refined),
              static_cast<long long>(s.cells_at_max), s.noise_relative_rms,
              NoiseRelativeRms(var_on_grid, on_grid.Rms()));
  return 0;
}

int Compare(int argc, char** argv) {
  const LightField cand = io::ReadLightFieldNpy(argv[2]);
  const LightField ref = io::ReadLightFieldNpy(argv[3]);
  const double full_ref_rms = ref.Rms();
  const LightField cand_grid = pipeline::TruthOnGrid(cand, kPipelineGrid, 3, argv[2]);
  const LightField ref_grid = pipeline::TruthOnGrid(ref, kPipelineGrid, 3, argv[3]);
  std::printf("diff_truth_grid=%.5f diff_pipeline_grid=%.5f", RmsDifference(cand, ref) / full_ref_rms,
              RmsDifference(cand_grid, ref_grid) / ref_grid.Rms());
  if (argc > 4) {
    const LightField var = io::ReadLightFieldNpy(argv[4]);
    const LightField var_grid = pipeline::TruthNoiseOnGrid(var, kPipelineGrid, 3, argv[4]);
    std::printf(" noise_truth_grid=%.5f noise_pipeline_grid=%.5f", NoiseRelativeRms(var, full_ref_rms),
                NoiseRelativeRms(var_grid, ref_grid.Rms()));
  }
  std::printf("\n");
  return 0;
}

int Frame(char** argv) {
  using namespace acquisition;
  const Scene scene = LoadScene(std::string(NFP_SCENES_DIR) + "/" + argv[2] + ".yaml");
  const RigSpec rig = LoadRigSpec(argv[3]);
  const size_t position = static_cast<size_t>(std::atoi(argv[4]));
  const RigRealisation real = RealiseRig(rig);
  NFP_CHECK(position < real.true_camera_from_luminaire.size());
  const CameraIntrinsics& camera = real.true_camera;
  const Tracer tracer(scene);
  const PixelRays rays(camera, SimulateOptions{}.luminance_subsamples_per_axis, 1);
  auto render = [&](uint64_t seed) {
    const RgbImage img = RenderImage(
        rays, real.true_camera_from_luminaire[position],
        [&](const Ray& ray, Rng& rng) { return tracer.Radiance(ray, rng, nullptr); }, seed, 2);
    std::vector<double> y(static_cast<size_t>(img.width) * img.height);
    for (size_t i = 0; i < y.size(); ++i) {
      y[i] = kLuminanceWeights[0] * img.channel(0)[i] + kLuminanceWeights[1] * img.channel(1)[i] +
             kLuminanceWeights[2] * img.channel(2)[i];
    }
    return y;
  };
  const std::vector<double> y1 = render(101), y2 = render(202);
  const double top = std::max(*std::max_element(y1.begin(), y1.end()), *std::max_element(y2.begin(), y2.end()));
  std::vector<double> ratio;
  double sum_trace = 0, sum_sensor = 0;
  int above = 0;
  const SensorModel& sensor = rig.sensor;
  for (int py = 0; py < camera.height_px; ++py) {
    for (int px = 0; px < camera.width_px; ++px) {
      const size_t i = static_cast<size_t>(py) * camera.width_px + px;
      const double y = 0.5 * (y1[i] + y2[i]);
      if (!(y > 0.01 * top)) continue;
      const double per_radiance = sensor.responsivity * Vignetting(camera, sensor, px, py);  // e per (cd/m^2 s)
      double exposure = 0;
      for (double t : rig.exposures.luminance_s) {
        if (y * per_radiance * t < sensor.full_well_e) exposure = std::max(exposure, t);
      }
      if (exposure == 0) continue;  // saturated in every frame
      const double e = y * per_radiance * exposure, k = per_radiance * exposure;
      const double var_sensor =
          (e + sensor.read_noise_e * sensor.read_noise_e + sensor.gain_e_per_dn * sensor.gain_e_per_dn / 12) / (k * k);
      const double var_trace = 0.5 * (y1[i] - y2[i]) * (y1[i] - y2[i]);
      ratio.push_back(var_trace / var_sensor);
      sum_trace += var_trace;
      sum_sensor += var_sensor;
      above += var_trace > var_sensor;
    }
  }
  if (ratio.empty()) {  // the luminaire is not in this frame
    std::printf("pixels=0 median_ratio=0 mean_ratio=0 share_above=0\n");
    return 0;
  }
  std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
  std::printf("pixels=%zu median_ratio=%.4g mean_ratio=%.4g share_above=%.4f\n", ratio.size(),
              ratio[ratio.size() / 2], sum_trace / sum_sensor, double(above) / double(ratio.size()));
  return 0;
}

}  // namespace
}  // namespace nfp

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "trace" && argc >= 5) return nfp::Trace(argc, argv);
    if (mode == "compare" && argc >= 4) return nfp::Compare(argc, argv);
    if (mode == "frame" && argc == 5) return nfp::Frame(argv);
    std::fprintf(stderr, "usage: truth_noise trace SCENE N OUT [first max target seed threads]\n"
                         "       truth_noise compare CANDIDATE.npy REFERENCE.npy [CANDIDATE_noise_variance.npy]\n"
                         "       truth_noise frame SCENE RIG POSITION\n");
    return 2;
  } catch (const nfp::Error& e) {
    std::fprintf(stderr, "truth_noise: %s\n", e.what());
    return 1;
  }
}
