// nfp table1: the paper's Table 1 on our three scenes, beside the paper's own
// figures, printed and optionally written as docs/table1.md.
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/data_lookup.h"
#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/scene.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/render/table1.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

struct Table1Args {
  std::string scenes = "lamp,spheres,room";
  std::string out;
  std::string cache;
  int grid = 32;
  double truth_noise = 0.02;  // TruthOptions::target_relative_noise
  int repeats = 15;
  int threads = 0;
  uint64_t seed = 1;
};

fs::path DefaultCache() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "nfp" / "table1";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "nfp" / "table1";
  return fs::temp_directory_path() / "nfp-table1-cache";
}

std::string Machine() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, model = "an unknown CPU";
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) model = line.substr(colon + 2);
      break;
    }
  }
  return model + " (" + std::to_string(std::thread::hardware_concurrency()) + " hardware threads; slices on one)";
}

std::string NowUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%d %H:%M UTC", &tm);
  return buffer;
}

int RunTable1(const Table1Args& a) {
  std::vector<std::string> names;
  std::stringstream list(a.scenes);
  for (std::string name; std::getline(list, name, ',');)
    if (!name.empty()) names.push_back(name);
  if (names.empty()) throw Error({.field = "--scenes", .value = a.scenes, .rule = "name at least one scene"});
  const fs::path cache = a.cache.empty() ? DefaultCache() : fs::path(a.cache);
  const GridShape shape = MakeGridShape(a.grid, a.grid, a.grid, a.grid);
  acquisition::TruthOptions truth;
  truth.target_relative_noise = a.truth_noise;
  truth.seed = a.seed;
  truth.threads = a.threads;
  truth.Validate();
  render::Table1Options options;
  options.slice_repeats = a.repeats;
  options.Validate();

  std::vector<render::Table1Scene> results;
  for (const std::string& name : names) {
    const fs::path file = SceneFile(name, "--scenes");
    const std::string text = ReadFile(file, 4 << 20);
    const acquisition::Scene scene = acquisition::LoadScene(file);
    const Patch& patch = scene.patches.front();
    std::printf("table1  %s: patch %s, %s, truth to %.3g %% noise (cache %s)\n", scene.name.c_str(),
                patch.name.c_str(), shape.ToString().c_str(), 100 * a.truth_noise, cache.string().c_str());
    std::fflush(stdout);
    std::unique_ptr<ProgressBar> bar = std::make_unique<ProgressBar>("truth " + scene.name, 1000);
    std::mutex mutex;
    bool from_cache = false;
    double seconds = 0.0;
    const LightField field = render::CachedTrueLightField(
        scene, text, patch, shape, truth, cache, &from_cache, &seconds, [&](double fraction) {
          std::lock_guard<std::mutex> lock(mutex);
          bar->Update(static_cast<int64_t>(1000 * fraction));
        });
    bar.reset();
    const render::PaperTable1Scene* paper = render::FindPaperTable1Scene(scene.name);
    const std::vector<double> shares =
        paper ? render::PaperKeepShares(*paper) : std::vector<double>{1.0, 0.3, 0.1, 0.01};
    render::Table1Scene row = render::ComputeTable1Scene(scene.name, field, patch, shares, options);
    row.truth_target_noise = a.truth_noise;
    row.truth_seconds = seconds;
    row.truth_from_cache = from_cache;
    results.push_back(row);
    std::printf("%s", render::FormatTable1Text(std::span<const render::Table1Scene>(&results.back(), 1)).c_str());
    std::fflush(stdout);
  }
  if (!a.out.empty()) {
    char noise[32];
    std::snprintf(noise, sizeof noise, "%g", a.truth_noise);
    std::string command = "nfp table1 --scenes " + a.scenes + " --truth-noise " + noise;
    if (a.grid != 32) command += " --grid " + std::to_string(a.grid);
    if (a.seed != 1) command += " --seed " + std::to_string(a.seed);
    command += " --out " + a.out;
    WriteFileAtomic(a.out, render::FormatTable1Markdown(results, command, NowUtc(), Machine()));
    std::printf("wrote %s\n", a.out.c_str());
  }
  return 0;
}

}  // namespace

void SetupTable1(CLI::App& app, Run& run) {
  auto a = std::make_shared<Table1Args>();
  app.add_option("--scenes", a->scenes, "comma-separated scenes: names in configs/scenes/ or .yaml paths")
      ->capture_default_str();
  app.add_option("--out", a->out, "write the markdown table here (e.g. docs/table1.md)");
  app.add_option("--cache", a->cache, "cache directory for the true light fields (default: ~/.cache/nfp/table1)");
  app.add_option("--grid", a->grid, "samples per axis (the paper: 32)")->capture_default_str()->check(CLI::Range(2, 64));
  app.add_option("--truth-noise", a->truth_noise,
                 "target relative RMS noise of the true light field (adaptive sampling; 0: 16 samples per cell)")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app.add_option("--repeats", a->repeats, "timed slice repeats (the median is reported)")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--seed", a->seed, "seed of the true light field's sub-samples")->capture_default_str();
  app.add_option("--threads", a->threads, "threads for tracing (0: all cores)")->check(CLI::NonNegativeNumber);
  app.callback([&run, a] { run = [a] { return RunTable1(*a); }; });
}

}  // namespace nfp::cli
