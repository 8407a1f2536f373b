// Where nfp finds its data files by name: the pipeline presets (configs/),
// the scenes (configs/scenes/) and the simulated rigs (sim_rigs/), shared by
// the commands that take them. The same lookup serves the source tree and an
// installed copy (`cmake --install`), so names work from any directory.
#pragma once

#include <filesystem>
#include <string>

namespace nfp::cli {

// The directory holding configs/ and sim_rigs/: the installed copy beside the
// executable (<prefix>/share/nearfield for <prefix>/bin/nfp) if it exists,
// otherwise the source tree nfp was built from.
std::filesystem::path DataDir();

// A scene is a path to a .yaml file (anything ending in .yaml or containing a
// '/', returned as given) or the name of one in configs/scenes/, looked up
// under the working directory and then DataDir(). Throws nfp::Error naming
// `field` (the option, e.g. "--scene") and listing the built-in scenes if a
// name matches no file.
std::filesystem::path SceneFile(const std::string& scene, const std::string& field);

// A rig is a path (returned as given if it exists or is absolute; a relative
// one that does not exist here is looked up under DataDir(), so the default
// sim_rigs/default.yaml works anywhere) or a name in sim_rigs/ ("default").
// Throws nfp::Error naming --rig if a name matches no file.
std::filesystem::path RigFile(const std::string& rig);

// A pipeline configuration: a .yaml path or a preset's name (fast, balanced,
// accurate), looked up under the working directory's configs/ and then
// DataDir() (pipeline::FindConfigFile's rules).
std::filesystem::path ConfigFile(const std::string& config);

}  // namespace nfp::cli
