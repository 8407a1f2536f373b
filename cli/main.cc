// nfp: the nearfield command-line tool. It parses arguments and calls the
// libraries; the work is theirs. Errors in the input exit with status 1 and
// one message; usage errors with CLI11's status.
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "nfp/core/error.h"

namespace {

struct Command {
  const char* name;
  const char* help;
  void (*setup)(CLI::App&, nfp::cli::Run&);
};

constexpr Command kCommands[] = {
    {"calibrate", "Calibrate the camera and gantry poses from a capture (or a folder of board photos)",
     nfp::cli::SetupCalibrate},
    {"check", "Validate a capture directory: every problem at once, exit 0 only when nfp process would accept it",
     nfp::cli::SetupCheck},
    {"data", "Say where the presets, scenes and rigs are found, and list them by name", nfp::cli::SetupData},
    {"demo", "The whole job: simulate the default rig and the lamp, process it, write the .wlf and the report", nfp::cli::SetupDemo},
    {"export", "Far-field intensity from .wlf files as IES LM-63 and EULUMDAT tables", nfp::cli::SetupExport},
    {"encode", "Compress a dense light field (.npy or .exr atlas) into a .wlf file", nfp::cli::SetupEncode},
    {"decode", "Expand a .wlf file into a dense light field (.npy or .exr atlas)", nfp::cli::SetupDecode},
    {"illuminance", "Illuminance on a plane of receivers from .wlf files (beside the far field and the truth)",
     nfp::cli::SetupIlluminance},
    {"import", "Build a capture directory from a real rig's images, gantry log and header", nfp::cli::SetupImport},
    {"info", "Describe a .wlf file: grid, coefficients, bytes, error, flux", nfp::cli::SetupInfo},
    {"eval", "Evaluate a .wlf file at points (u, v, kappa, lambda) from a .npy", nfp::cli::SetupEval},
    {"plan", "Plan gantry positions where a first capture under-samples the light field (positions.yaml)",
     nfp::cli::SetupPlan},
    {"process", "Calibrate, resample, encode and report a capture directory (cached stages)", nfp::cli::SetupProcess},
    {"render", "Render a perspective view of a .wlf luminaire (beside a dense truth, optionally)", nfp::cli::SetupRender},
    {"resample", "Resample a calibrated capture onto a patch's light-field grid", nfp::cli::SetupResample},
    {"simulate", "Simulate a gantry rig photographing a scene into a capture directory", nfp::cli::SetupSimulate},
    {"merge-shards", "Merge the shard directories of nfp simulate --shard K/N into one capture directory, or of nfp resample --shard K/N into one light field",
     nfp::cli::SetupMergeShards},
    {"slice", "Reconstruct one direction's (or one point's) image from a .wlf file", nfp::cli::SetupSlice},
    {"table1", "Reproduce the paper's Table 1 on the lamp, spheres and room scenes at 32^4", nfp::cli::SetupTable1},
    {"view", "Look around a .wlf luminaire in a browser: a loopback server with frames rendered level by level",
     nfp::cli::SetupView},
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nearfield: near-field photometry of luminaires"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "nfp 0.1.0");
  nfp::cli::Run run;
  for (const Command& command : kCommands) {
    CLI::App* sub = app.add_subcommand(command.name, command.help);
    command.setup(*sub, run);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run();
  } catch (const nfp::Error& e) {
    std::fprintf(stderr, "nfp: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nfp: internal error: %s\n", e.what());
    return 3;
  }
}
