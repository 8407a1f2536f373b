// nfp import: a real rig's images and gantry log in, a capture directory out
// (acquisition/capture_import.h; docs/capture-format.md "Importing").
#include <cstdio>
#include <memory>
#include <vector>

#include "cli/commands.h"
#include "nfp/acquisition/capture_import.h"

namespace nfp::cli {
namespace {

struct ImportArgs {
  std::string header, images, log, intrinsics, output, darks, flat, reference, response;
  double intrinsics_exposure_s = 0, flat_exposure_s = 0, reference_exposure_s = 0;
  int flat_frames_averaged = 1;
  std::vector<int> reference_region_px;
  double reference_luminance_cd_m2 = 0, reference_uncertainty_rel = 0;
};

int RunImport(const ImportArgs& a) {
  acquisition::ImportOptions o;
  o.header = a.header;
  o.images = a.images;
  o.log = a.log;
  o.intrinsics = a.intrinsics;
  o.intrinsics_exposure_s = a.intrinsics_exposure_s;
  o.output = a.output;
  o.darks = a.darks;
  o.flat = a.flat;
  o.flat_exposure_s = a.flat_exposure_s;
  o.flat_frames_averaged = a.flat_frames_averaged;
  o.reference = a.reference;
  o.reference_exposure_s = a.reference_exposure_s;
  o.reference_region_px = a.reference_region_px;
  o.reference_luminance_cd_m2 = a.reference_luminance_cd_m2;
  o.reference_uncertainty_rel = a.reference_uncertainty_rel;
  o.response = a.response;
  std::printf("import  %s (log %s, header %s) -> %s\n", a.images.c_str(), a.log.c_str(), a.header.c_str(),
              a.output.c_str());
  const acquisition::ImportSummary s = acquisition::ImportCapture(o);
  std::printf("  wrote  %d positions, %d intrinsics views, %d frames, %d of them dark (nfp check %s reads every frame)\n",
              s.positions, s.intrinsics_views, s.frames, s.dark_frames, a.output.c_str());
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
  app.add_option("--darks", a->darks, "folder of the log's dark frames (rows of kind dark; default: --images)");
  app.add_option("--flat", a->flat, "flat-field frame: a uniform source filling the view (docs/capture-format.md)");
  app.add_option("--flat-exposure", a->flat_exposure_s, "its exposure, seconds");
  app.add_option("--flat-frames", a->flat_frames_averaged, "how many exposures the flat file averages")
      ->check(CLI::Range(1, 100000));
  app.add_option("--reference", a->reference, "frame of a patch of known luminance");
  app.add_option("--reference-exposure", a->reference_exposure_s, "its exposure, seconds");
  app.add_option("--reference-region", a->reference_region_px, "the patch's pixels: X,Y,WIDTH,HEIGHT")
      ->delimiter(',')
      ->expected(4);
  app.add_option("--reference-luminance", a->reference_luminance_cd_m2, "the patch's luminance, cd/m^2");
  app.add_option("--reference-uncertainty", a->reference_uncertainty_rel,
                 "its relative standard uncertainty (0.01 = 1 %)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--response", a->response,
                 "the camera's inverse response: CSV with columns raw_dn, linear_dn (the linear DN each raw DN "
                 "stands for)");
  app.callback([&run, a] { run = [a] { return RunImport(*a); }; });
}

}  // namespace nfp::cli
