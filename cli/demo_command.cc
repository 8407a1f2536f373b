// nfp demo: the whole job on the built-in default. Simulate the default rig
// (sim_rigs/default.yaml) photographing the lamp scene, then process the
// capture (calibrate, resample, encode, report) and say what was made.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <functional>

#include "cli/commands.h"
#include "cli/data_lookup.h"
#include "cli/process_support.h"
#include "cli/progress.h"
#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/rig.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/error.h"

namespace nfp::cli {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct DemoArgs {
  std::string output = "demo_out";
  std::string capture;  // empty: a temporary directory, removed at the end
  std::string config = "balanced";
  int threads = 0;
  bool quiet = false;
};

// Removes a temporary capture when the demo ends, however it ends.
struct TemporaryDir {
  fs::path path;
  ~TemporaryDir() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

int RunDemo(const DemoArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const fs::path rig_file = DataDir() / "sim_rigs/default.yaml";
  const fs::path scene_file = DataDir() / "configs/scenes/lamp.yaml";
  TemporaryDir temporary;
  fs::path capture = a.capture;
  if (capture.empty()) {
    temporary.path = fs::temp_directory_path() / ("nfp_demo_capture_" + std::to_string(::getpid()));
    fs::remove_all(temporary.path);
    capture = temporary.path;
  }
  // The configuration first: a bad one fails before a minute of simulation.
  pipeline::PipelineConfig config =
      pipeline::LoadPipelineConfig(ConfigFile(a.config));
  config.threads = a.threads;

  if (fs::exists(capture / "capture.yaml")) {
    std::printf("1. capture    reusing %s\n", capture.string().c_str());
  } else {
    auto t = std::chrono::steady_clock::now();
    const acquisition::RigSpec rig = acquisition::LoadRigSpec(rig_file);
    acquisition::SimulateOptions options;  // as nfp simulate's defaults: truth at 32^4
    options.threads = a.threads;
    StagedProgress progress("simulate ");
    acquisition::SimulateProgress callback;  // none when quiet: no bars
    if (!a.quiet) callback = std::ref(progress);
    const acquisition::SimulateSummary s = acquisition::SimulateCapture(
        rig, acquisition::LoadScene(scene_file), rig_file, scene_file, capture, options, callback);
    progress.Finish();
    std::printf("1. simulate   %s photographs the lamp scene: %d positions + %d intrinsics views, %d frames at %dx%d px, "
                "truth %s (%.1f s)\n",
                rig_file.filename().string().c_str(), s.positions, s.intrinsics_views, s.frames, rig.camera.width_px,
                rig.camera.height_px, options.truth_grid.ToString().c_str(), SecondsSince(t));
  }

  auto t = std::chrono::steady_clock::now();
  const pipeline::ProcessResult r = RunPipelineWithProgress(capture, config, a.output, std::nullopt, a.quiet);
  std::printf("2. process    configuration %s (%.1f s)\n", config.name.c_str(), SecondsSince(t));
  std::fputs(pipeline::FormatSummary(r).c_str(), stdout);
  std::printf("3. done       %.1f s in all; open %s in a browser (it needs nothing else)\n", SecondsSince(start),
              (r.out_dir / "report.html").string().c_str());
  return 0;
}

}  // namespace

void SetupDemo(CLI::App& app, Run& run) {
  auto a = std::make_shared<DemoArgs>();
  app.add_option("-o,--output", a->output, "output directory")->capture_default_str();
  app.add_option("--capture", a->capture,
                 "capture directory: simulated there if it has no capture.yaml, reused if it has "
                 "(default: a temporary one, removed)");
  app.add_option("-c,--config", a->config, "pipeline configuration: fast, balanced, accurate or a .yaml path")
      ->capture_default_str();
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", a->quiet, "nothing on stderr but errors: no log lines, no progress bars");
  app.callback([&run, a] { run = [a] { return RunDemo(*a); }; });
}

}  // namespace nfp::cli
