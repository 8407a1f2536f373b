#include "cli/scene_lookup.h"

#include "nfp/core/error.h"

namespace nfp::cli {

namespace fs = std::filesystem;

fs::path SceneFile(const std::string& scene, const std::string& field) {
  if (scene.ends_with(".yaml") || scene.find('/') != std::string::npos) return scene;
  for (const fs::path& dir : {fs::path("configs/scenes"), fs::path(NFP_SOURCE_DIR) / "configs/scenes"}) {
    if (fs::exists(dir / (scene + ".yaml"))) return dir / (scene + ".yaml");
  }
  throw Error({.field = field, .value = scene,
               .rule = "no such scene: give a .yaml path or one of spheres, lamp, room (configs/scenes/)"});
}

}  // namespace nfp::cli
