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
// Output is one line of key=value pairs, for the script to parse.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "nfp/acquisition/light_field.h"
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

}  // namespace
}  // namespace nfp

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "trace" && argc >= 5) return nfp::Trace(argc, argv);
    if (mode == "compare" && argc >= 4) return nfp::Compare(argc, argv);
    std::fprintf(stderr, "usage: truth_noise trace SCENE N OUT [first max target seed threads]\n"
                         "       truth_noise compare CANDIDATE.npy REFERENCE.npy [CANDIDATE_noise_variance.npy]\n");
    return 2;
  } catch (const nfp::Error& e) {
    std::fprintf(stderr, "truth_noise: %s\n", e.what());
    return 1;
  }
}
