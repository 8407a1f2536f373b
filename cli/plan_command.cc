// nfp plan: adaptive gantry positions from a first, sparse capture (plan/).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/capture_args.h"
#include "cli/commands.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/positions_yaml.h"
#include "nfp/core/error.h"
#include "nfp/plan/plan.h"

namespace nfp::cli {
namespace {

struct PlanArgs {
  std::string capture;
  std::string calibration;
  std::string output;
  std::string patch;
  std::string method = "depth";
  std::string grid = "16,16,16,16";
  int add = 0;
  int candidates = 0;
  bool gaps_only = false;
  bool extend_reach = false;
  int threads = 0;
};

int RunPlan(const PlanArgs& a) {
  const acquisition::CaptureManifest m = acquisition::ReadCaptureManifest(a.capture);
  const calibration::Calibration cal = LoadCalibration(a.calibration, m);
  const Patch& patch = a.patch.empty() ? m.patches.at(0) : m.FindPatch(a.patch);
  plan::PlanOptions o;
  o.add = a.add;
  o.candidates = a.candidates;
  o.grid = ParseGrid(a.grid);
  o.method = resample::ParseMethod(a.method);
  o.threads = a.threads;
  o.weigh_by_detail = !a.gaps_only;
  o.extend_reach = a.extend_reach;
  plan::PlanSummary s;
  const acquisition::PositionList list = plan::PlanPositions(m, cal, patch, o, &s);
  acquisition::WritePositionsYaml(a.output, list);
  std::printf("plan      %s, patch %s: %d positions kept, %d planned from %d candidates (%.1f s)\n", a.capture.c_str(),
              patch.name.c_str(), s.kept, s.added, s.candidates, s.seconds);
  std::printf("  predicted   the interpolation's squared error down to %.1f %% of the first pass's (the planner's "
              "measure, not a measured error)\n",
              100 * s.predicted_remaining);
  std::printf("  wrote       %s: nfp simulate --positions %s, or the rig's controller, visits them\n", a.output.c_str(),
              a.output.c_str());
  return 0;
}

}  // namespace

void SetupPlan(CLI::App& app, Run& run) {
  auto a = std::make_shared<PlanArgs>();
  app.add_option("capture", a->capture, "the first pass's capture directory (with capture.yaml)")->required();
  app.add_option("--calibration", a->calibration,
                 "its calibration.yaml (nfp calibrate or nfp process), or 'truth' / 'nominal' as nfp resample takes")
      ->required();
  app.add_option("--add", a->add, "positions to add")->required()->check(CLI::Range(1, 100000));
  app.add_option("-o,--output", a->output, "positions.yaml to write (the kept positions, then the planned ones)")
      ->required();
  app.add_option("--patch", a->patch, "reference patch name (default: the manifest's first)");
  app.add_option("--method", a->method, "the first pass's resampling: depth, interpolate, nearest or splat")
      ->capture_default_str();
  app.add_option("--grid", a->grid, "the first pass's grid, N or Nu,Nv,Nk,Nl")->capture_default_str();
  app.add_option("--candidates", a->candidates, "candidate gantry positions (0: 16 per captured one, at least 512)")
      ->check(CLI::Range(0, 1000000));
  app.add_flag("--gaps-only", a->gaps_only, "fill the largest gaps between cameras, whatever the light field (a baseline)");
  app.add_flag("--extend-reach", a->extend_reach, "candidates more grazing than the first pass's most grazing camera too");
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.callback([&run, a] { run = [a] { return RunPlan(*a); }; });
}

}  // namespace nfp::cli
