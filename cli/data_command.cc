// nfp data: where nfp finds its presets, scenes and rigs, and which there
// are. Each file is parsed, so a listed name is one the other commands accept.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/data_lookup.h"
#include "nfp/acquisition/rig.h"
#include "nfp/acquisition/scene.h"
#include "nfp/pipeline/config.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

// The names (file stems) of the .yaml files in `dir`, sorted, each parsed by `load`.
std::string Names(const fs::path& dir, const std::function<void(const fs::path&)>& load) {
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".yaml") continue;
    load(entry.path());
    names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : " ") + n;
  return out;
}

int RunData() {
  const fs::path data = DataDir();
  std::printf("data     %s\n", data.string().c_str());
  std::printf("presets  %s\n",
              Names(data / "configs", [](const fs::path& p) { pipeline::LoadPipelineConfig(p); }).c_str());
  std::printf("scenes   %s\n",
              Names(data / "configs/scenes", [](const fs::path& p) { acquisition::LoadScene(p); }).c_str());
  std::printf("rigs     %s\n", Names(data / "sim_rigs", [](const fs::path& p) { acquisition::LoadRigSpec(p); }).c_str());
  return 0;
}

}  // namespace

void SetupData(CLI::App& /*app*/, Run& run) { run = RunData; }

}  // namespace nfp::cli
