// nfp import: a real rig's images and gantry log in, a capture directory out
// (acquisition/capture_import.h; docs/capture-format.md "Importing").
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "nfp/acquisition/capture_import.h"

namespace nfp::cli {
namespace {

struct ImportArgs {
  std::string header, images, log, intrinsics, output;
  double intrinsics_exposure_s = 0;
};

int RunImport(const ImportArgs& a) {
  acquisition::ImportOptions o;
  o.header = a.header;
  o.images = a.images;
  o.log = a.log;
  o.intrinsics = a.intrinsics;
  o.intrinsics_exposure_s = a.intrinsics_exposure_s;
  o.output = a.output;
  std::printf("import  %s (log %s, header %s) -> %s\n", a.images.c_str(), a.log.c_str(), a.header.c_str(),
              a.output.c_str());
  const acquisition::ImportSummary s = acquisition::ImportCapture(o);
  std::printf("  wrote  %d positions, %d intrinsics views, %d frames (nfp check %s reads every frame)\n",
              s.positions, s.intrinsics_views, s.frames, a.output.c_str());
  return 0;
}

}  // namespace

void SetupImport(CLI::App& app, Run& run) {
  auto a = std::make_shared<ImportArgs>();
  app.add_option("--images", a->images, "folder of the log's image files")->required();
  app.add_option("--log", a->log, "gantry log, .csv or .yaml: file, kind, azimuth_deg, elevation_deg, exposure_s "
                                  "[, position, roll_deg, gain] per image (any case)")
      ->required();
  app.add_option("--header", a->header, "capture.yaml without intrinsics and positions: rig, camera, sensor, board, "
                                        "patches (docs/capture-format.md)")
      ->required();
  app.add_option("--intrinsics", a->intrinsics, "folder of board views for intrinsic calibration");
  app.add_option("--intrinsics-exposure", a->intrinsics_exposure_s, "their exposure, seconds");
  app.add_option("-o,--output", a->output, "capture directory to create")->required();
  app.callback([&run, a] { run = [a] { return RunImport(*a); }; });
}

}  // namespace nfp::cli
