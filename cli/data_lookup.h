// Finding the scene file a command-line argument names, shared by the
// commands that take scenes (simulate, table1).
#pragma once

#include <filesystem>
#include <string>

namespace nfp::cli {

// A scene is a path to a .yaml file (anything ending in .yaml or containing a
// '/', returned as given) or the name of one in configs/scenes/, looked up
// under the working directory and then the source tree. Throws nfp::Error
// naming `field` (the option, e.g. "--scene") and listing the built-in scenes
// if a name matches no file.
std::filesystem::path SceneFile(const std::string& scene, const std::string& field);

}  // namespace nfp::cli
