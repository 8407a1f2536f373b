// nfp process: a capture directory in; calibration, light field, .wlf and
// report out (the work is nfp::pipeline's).
#include <cstdio>
#include <memory>
#include <mutex>

#include "cli/commands.h"
#include "cli/data_lookup.h"
#include "cli/process_support.h"
#include "cli/progress.h"
#include "nfp/pipeline/config.h"
#include "nfp/pipeline/pipeline.h"

namespace nfp::cli {
namespace {

struct ProcessArgs {
  std::string capture;
  std::string config = "balanced";
  std::string output;
  std::string budget;
  int threads = -1;
  bool quiet = false;
};

int RunProcess(const ProcessArgs& a) {
  pipeline::PipelineConfig config =
      pipeline::LoadPipelineConfig(ConfigFile(a.config));
  if (a.threads >= 0) config.threads = a.threads;
  std::optional<pipeline::BudgetChoice> budget;
  if (!a.budget.empty()) budget = pipeline::ParseBudgetSpec(a.budget);
  const pipeline::ProcessResult result = RunPipelineWithProgress(a.capture, config, a.output, budget, a.quiet);
  std::fputs(pipeline::FormatSummary(result).c_str(), stdout);
  return 0;
}

}  // namespace

pipeline::ProcessResult RunPipelineWithProgress(const fs::path& capture, const pipeline::PipelineConfig& config,
                                                const fs::path& output,
                                                const std::optional<pipeline::BudgetChoice>& budget, bool quiet) {
  pipeline::ProcessOptions options;
  options.stages = pipeline::LibraryStages();
  options.budget = budget;
  auto bar = std::make_shared<std::unique_ptr<ProgressBar>>();
  auto label = std::make_shared<std::string>();
  auto mutex = std::make_shared<std::mutex>();
  // Quiet means nothing on stderr but an error: no bars, no log lines.
  if (quiet) {
    options.console = [](const std::string&) {};
    return pipeline::Process(capture, config, output, options);
  }
  options.progress = [bar, label, mutex](const std::string& now, int64_t done, int64_t total) {
    std::lock_guard<std::mutex> lock(*mutex);
    if (now != *label || !*bar) {
      bar->reset();
      *label = now;
      *bar = std::make_unique<ProgressBar>(now, total);
    }
    (*bar)->Update(done);
    if (done >= total) bar->reset();
  };
  options.console = [bar, mutex](const std::string& line) {
    std::lock_guard<std::mutex> lock(*mutex);
    bar->reset();  // finish a bar's line before the log line
    std::fprintf(stderr, "%s\n", line.c_str());
  };
  pipeline::ProcessResult result = pipeline::Process(capture, config, output, options);
  bar->reset();
  return result;
}

void SetupProcess(CLI::App& app, Run& run) {
  auto a = std::make_shared<ProcessArgs>();
  app.add_option("capture", a->capture, "capture directory (with capture.yaml)")->required();
  app.add_option("-c,--config", a->config, "configuration: fast, balanced, accurate or a .yaml path")
      ->capture_default_str();
  app.add_option("-o,--output", a->output, "output directory (created; a rerun reuses unchanged stages)")->required();
  app.add_option("--budget", a->budget,
                 "codec budget, overriding the configuration: auto, lossless, relative_rms:F, rms:X, bytes:N, count:N");
  app.add_option("--threads", a->threads, "threads (0: all cores; default: the configuration's)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", a->quiet,
               "nothing on stderr but errors: no log lines, no progress bars (the summary still goes to stdout)");
  app.callback([&run, a] { run = [a] { return RunProcess(*a); }; });
}

}  // namespace nfp::cli
