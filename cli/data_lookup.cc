#include "cli/data_lookup.h"

#include <system_error>

#include "nfp/core/error.h"
#include "nfp/pipeline/config.h"

#ifndef NFP_DATA_FROM_BIN
#error "NFP_DATA_FROM_BIN must name the installed data directory relative to the installed nfp's directory"
#endif

namespace nfp::cli {

namespace fs = std::filesystem;

namespace {

bool IsPath(const std::string& name) { return name.ends_with(".yaml") || name.find('/') != std::string::npos; }

}  // namespace

fs::path DataDir() {
  // /proc/self/exe is the binary itself, wherever it was started from.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = (exe.parent_path() / NFP_DATA_FROM_BIN).lexically_normal();
    if (fs::is_directory(installed / "configs", ec)) return installed;
  }
  return fs::path(NFP_SOURCE_DIR);
}

fs::path SceneFile(const std::string& scene, const std::string& field) {
  if (IsPath(scene)) return scene;
  for (const fs::path& dir : {fs::path("configs/scenes"), DataDir() / "configs/scenes"}) {
    if (fs::exists(dir / (scene + ".yaml"))) return dir / (scene + ".yaml");
  }
  throw Error({.field = field, .value = scene,
               .rule = "no such scene: give a .yaml path or one of spheres, lamp, room (" +
                       (DataDir() / "configs/scenes").string() + ")"});
}

fs::path RigFile(const std::string& rig) {
  if (!IsPath(rig)) {
    for (const fs::path& dir : {fs::path("sim_rigs"), DataDir() / "sim_rigs"}) {
      if (fs::exists(dir / (rig + ".yaml"))) return dir / (rig + ".yaml");
    }
    throw Error({.field = "--rig", .value = rig,
                 .rule = "no such rig: give a .yaml path or the name of one in " + (DataDir() / "sim_rigs").string()});
  }
  const fs::path path(rig);
  if (fs::exists(path) || path.is_absolute()) return path;
  const fs::path in_data = DataDir() / path;
  return fs::exists(in_data) ? in_data : path;
}

fs::path ConfigFile(const std::string& config) { return pipeline::FindConfigFile(config, DataDir() / "configs"); }

}  // namespace nfp::cli
