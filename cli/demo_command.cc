// nfp demo: the main job on a built-in default. For now: make the built-in
// lamp light field, encode it, check the file against the exact error
// account, and write what it made.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/commands.h"
#include "cli/report.h"
#include "nfp/codec/photometry.h"
#include "nfp/codec/slice.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/file_io.h"
#include "nfp/core/synthetic.h"
#include "nfp/io/image.h"
#include "nfp/io/npy.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct DemoArgs {
  std::string output = "demo_out";
  int size = 32;
  double rel_rms = 0.05;
};

int RunDemo(const DemoArgs& a) {
  fs::create_directories(a.output);
  const fs::path dir(a.output);
  auto t = std::chrono::steady_clock::now();
  const GridShape shape = MakeGridShape(a.size, a.size, a.size, a.size);
  const LightField field = BaffledLampLightField(shape, 3);
  std::printf("1. light field  built-in baffled lamp, %s RGB, 0.6 x 0.3 m patch, data RMS %.4g cd/m^2 (%.2f s)\n",
              shape.ToString().c_str(), field.Rms(), SecondsSince(t));
  io::WriteLightFieldNpy(dir / "lamp.npy", field);

  t = std::chrono::steady_clock::now();
  EncodeOptions options;
  options.patch = BaffledLampPatch();
  options.budget = Budget::RelativeRms(a.rel_rms);
  options.quantization.kind = Quantization::Kind::kAutoStep;
  CompressedLightField compressed = CompressedLightField::Encode(field, options);
  const fs::path wlf = dir / "lamp.wlf";
  compressed.mutable_stats().file_bytes = codec::WriteWlf(wlf, compressed, options.zstd_level);
  std::printf("2. encode       relative RMS budget %.3f, joint colour tree, automatic quantization (%.2f s)\n",
              a.rel_rms, SecondsSince(t));
  PrintSummary(compressed, stdout);

  t = std::chrono::steady_clock::now();
  const CompressedLightField reread = codec::ReadWlf(wlf);
  const LightField decoded = reread.Decode();
  const double measured = RmsDifference(field, decoded);
  double dense_sum = 0;
  for (int c = 0; c < 3; ++c)
    for (float x : field.channel(c)) dense_sum += kLuminanceWeights[c] * x;
  const double dense_flux = 4.0 * options.patch.area_m2() * dense_sum / static_cast<double>(shape.samples());
  const double root_flux = codec::TotalFlux(reread).luminous_lm;
  std::printf("3. check        re-read %s: measured RMS %.6g vs predicted %.6g (equation 5); flux %.6g lm from the root vs %.6g lm dense (%.2f s)\n",
              wlf.string().c_str(), measured, reread.stats().predicted_rms, root_flux, dense_flux, SecondsSince(t));

  t = std::chrono::steady_clock::now();
  const codec::Image nadir = codec::DirectionalSlice(reread, 0.5, 0.5);
  io::WriteImage(dir / "slice_nadir.png", nadir.data.data(), nadir.width, nadir.height, nadir.channels, true);
  const codec::Image oblique = codec::DirectionalSlice(reread, 0.8, 0.5);
  io::WriteImage(dir / "slice_oblique.png", oblique.data.data(), oblique.width, oblique.height, oblique.channels, true);
  const codec::Image angular = codec::PositionalSlice(reread, 0.5, 0.5);
  io::WriteImage(dir / "angular_centre.png", angular.data.data(), angular.width, angular.height, angular.channels, true);
  const codec::Image intensity = codec::FarFieldIntensity(reread);
  io::WriteImage(dir / "intensity.exr", intensity.data.data(), intensity.width, intensity.height, intensity.channels, false);
  compressed.mutable_stats().file_bytes = reread.stats().file_bytes ? reread.stats().file_bytes : fs::file_size(wlf);
  nlohmann::json summary = SummaryJson(reread);
  summary["bytes"] = fs::file_size(wlf);
  summary["measured_rms"] = measured;
  summary["dense_luminous_flux_lm"] = dense_flux;
  WriteFileAtomic(dir / "lamp.json", summary.dump(2) + "\n");
  std::printf("4. outputs      %s: lamp.npy (input), lamp.wlf, lamp.json, slice_nadir.png, slice_oblique.png, angular_centre.png, intensity.exr (%.2f s)\n",
              dir.string().c_str(), SecondsSince(t));
  return 0;
}

}  // namespace

void SetupDemo(CLI::App& app, Run& run) {
  auto a = std::make_shared<DemoArgs>();
  app.add_option("-o,--output", a->output, "output directory")->capture_default_str();
  app.add_option("--size", a->size, "samples per axis (power of two)")->capture_default_str()->check(CLI::Range(2, 64));
  app.add_option("--rel-rms", a->rel_rms, "relative RMS error budget")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app.callback([&run, a] { run = [a] { return RunDemo(*a); }; });
}

}  // namespace nfp::cli
