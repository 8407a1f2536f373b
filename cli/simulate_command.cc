// nfp simulate: a rig file and a scene in, a capture directory out.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <functional>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>

#include "cli/capture_args.h"
#include "cli/commands.h"
#include "nfp/acquisition/positions_yaml.h"
#include "cli/progress.h"
#include "cli/data_lookup.h"
#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/capture_import.h"
#include "nfp/core/error.h"
#include "nfp/resample/shard.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  std::string rig = "sim_rigs/default.yaml";
  std::string scene = "lamp";
  std::string output;
  int truth_size = 32;
  double truth_noise = 0.02;
  int truth_first_samples = 16;
  int truth_max_samples = 128;
  int luminance_subsamples = 2;
  int target_subsamples = 4;
  bool rgb = false;
  bool exr = false;
  bool no_truth = false;
  std::string positions;  // a positions.yaml replacing the rig's layout
  int threads = 0;
  std::string shard;  // "K/N": this process's shard of N
  std::string layout = "capture";  // or "generic": what a real rig leaves, for nfp import
};

int RunSimulate(const SimulateArgs& a) {
  const fs::path scene_file = SceneFile(a.scene, "--scene");
  const fs::path rig_file = RigFile(a.rig);
  acquisition::RigSpec rig = acquisition::LoadRigSpec(rig_file);
  if (!a.positions.empty()) {
    rig.positions.layout = acquisition::PositionLayout::kList;
    rig.positions.list = acquisition::Angles(acquisition::ReadPositionsYaml(a.positions));
    std::printf("positions %zu from %s (the rig's layout replaced)\n", rig.positions.list.size(), a.positions.c_str());
  }
  const acquisition::Scene scene = acquisition::LoadScene(scene_file);
  acquisition::SimulateOptions options;
  options.truth_grid = MakeGridShape(a.truth_size, a.truth_size, a.truth_size, a.truth_size);
  options.truth_target_noise = a.truth_noise;
  options.truth_first_samples = a.truth_first_samples;
  options.truth_max_samples = a.truth_max_samples;
  options.luminance_subsamples_per_axis = a.luminance_subsamples;
  options.target_subsamples_per_axis = a.target_subsamples;
  options.rgb_frames = a.rgb;
  options.float_frames = a.exr;
  options.write_truth_light_field = !a.no_truth;
  options.threads = a.threads;
  if (!a.shard.empty()) std::tie(options.shard, options.shards) = ParseShard(a.shard);
  std::printf("simulate  rig %s (%s), scene %s -> %s\n", rig_file.string().c_str(), rig.name.c_str(), scene_file.string().c_str(),
              a.output.c_str());
  StagedProgress progress;
  const bool generic = a.layout == "generic";
  if (generic && options.shards > 1) throw Error({.field = "--layout", .rule = "generic cannot be sharded"});
  // The generic layout: the capture simulated beside the output, exported, removed.
  const fs::path output(a.output);
  const fs::path capture_dir = generic ? output.parent_path() / ("." + output.filename().string() + ".capture") : output;
  if (generic) fs::remove_all(capture_dir);
  struct RemoveOnExit {
    fs::path path;
    ~RemoveOnExit() {
      std::error_code ec;
      if (!path.empty()) fs::remove_all(path, ec);
    }
  } remove{generic ? capture_dir : fs::path()};
  const acquisition::SimulateSummary s =
      acquisition::SimulateCapture(rig, scene, rig_file, scene_file, capture_dir, options, std::ref(progress));
  progress.Finish();
  if (generic) {
    acquisition::ExportGenericLayout(capture_dir, output);
    std::printf("  layout        generic: images/, positions.csv, header.yaml (and darks/, flat, reference if any);\n"
                "                nfp import $(cat %s/import_args.txt) -o CAPTURE_DIR, run in %s, rebuilds the capture\n",
                a.output.c_str(), a.output.c_str());
  }
  std::printf("  positions     %d (plus %d intrinsics views), %d frames, %dx%d px\n", s.positions,
              s.intrinsics_views, s.frames, rig.camera.width_px, rig.camera.height_px);
  std::printf("  rays          %.4g traced in %.1f s: %.3g rays/s\n", double(s.rays), s.trace_seconds,
              s.rays_per_second);
  if (options.write_truth_light_field) {
    std::printf("  truth         %s in %.1f s, estimated noise %.2f %% relative RMS (target %.2f %%; truth/truth.yaml)\n",
                options.truth_grid.ToString().c_str(), s.truth_seconds, 100 * s.truth_noise_relative_rms,
                100 * a.truth_noise);
  }
  if (options.shards > 1) {
    std::printf("  shard         %d of %d: its positions' frames and %s; merge the %d shards with nfp merge-shards\n",
                options.shard, options.shards, acquisition::kShardManifestFile, options.shards);
  }
  std::printf("  total         %.1f s\n", s.seconds);
  return 0;
}

struct MergeArgs {
  std::vector<std::string> shards;
  std::string output;
  std::string json;
};

int RunMerge(const MergeArgs& a) {
  if (fs::exists(fs::path(a.shards.front()) / resample::kResampleShardFile)) {
    return MergeResampleShards(a.shards, a.output, a.json);
  }
  if (!a.json.empty()) throw Error({.field = "--json", .rule = "is for resample shards (nfp resample --shard) only"});
  std::vector<fs::path> shards(a.shards.begin(), a.shards.end());
  acquisition::MergeCaptureShards(shards, a.output);
  std::printf("merged    %zu shards -> %s\n", shards.size(), a.output.c_str());
  return 0;
}

}  // namespace

void SetupSimulate(CLI::App& app, Run& run) {
  auto a = std::make_shared<SimulateArgs>();
  app.add_option("--rig", a->rig, "rig file or the name of one in sim_rigs/ (default)")->capture_default_str();
  app.add_option("--scene", a->scene, "scene: spheres, lamp, room, or a .yaml path")->capture_default_str();
  app.add_option("-o,--output", a->output, "capture directory to create")->required();
  app.add_option("--truth-size", a->truth_size, "true light field samples per axis")
      ->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--truth-noise", a->truth_noise,
                 "target relative RMS noise of the truth on its grid: more samples where cells need them (0: first batch only)")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app.add_option("--truth-first-samples", a->truth_first_samples,
                 "samples per cell for every cell of the truth (a power of two, at least 2)")
      ->capture_default_str();
  app.add_option("--truth-max-samples", a->truth_max_samples, "at most this many samples per cell (a power of two)")
      ->capture_default_str();
  app.add_option("--luminance-subsamples", a->luminance_subsamples, "sub-pixels per axis, lamp-on frames")
      ->capture_default_str()->check(CLI::Range(1, 16));
  app.add_option("--target-subsamples", a->target_subsamples, "sub-pixels per axis, board frames")
      ->capture_default_str()->check(CLI::Range(1, 16));
  app.add_flag("--rgb", a->rgb, "RGB luminance frames instead of photopic (Y) ones");
  app.add_flag("--exr", a->exr, "lamp-on frames as float EXR (noisy DN, not quantized)");
  app.add_flag("--no-truth", a->no_truth, "skip the true light field");
  app.add_option("--positions", a->positions, "positions.yaml (nfp plan's output): the gantry visits these instead of the rig's layout");
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--layout", a->layout,
                 "capture (a capture directory) or generic (images, positions.csv, darks, header.yaml: what a real "
                 "rig leaves and nfp import reads; no truth)")
      ->capture_default_str()
      ->check(CLI::IsMember({"capture", "generic"}));
  app.add_option("--shard", a->shard,
                 "K/N: only shard K of N (positions K, K+N, ...; shard 0 also the intrinsics views and truth) into a "
                 "shard directory for nfp merge-shards");
  app.callback([&run, a] { run = [a] { return RunSimulate(*a); }; });
}

void SetupMergeShards(CLI::App& app, Run& run) {
  auto a = std::make_shared<MergeArgs>();
  app.add_option("shards", a->shards,
                 "the shard directories of one nfp simulate --shard K/N (or nfp resample --shard K/N) run, any order")
      ->required();
  app.add_option("-o,--output", a->output,
                 "capture directory to create; for resample shards the light field .npy, its companions beside it")
      ->required();
  app.add_option("--json", a->json, "resample shards: also write the summary as JSON to this file (as nfp resample)");
  app.callback([&run, a] { run = [a] { return RunMerge(*a); }; });
}

}  // namespace nfp::cli
