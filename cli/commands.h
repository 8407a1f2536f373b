// The nfp subcommands. Each registers its options on a CLI11 subcommand and
// sets `run` to the function that does the work; main.cc holds the table.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace nfp::cli {

using Run = std::function<int()>;

void SetupEncode(CLI::App& app, Run& run);
void SetupDecode(CLI::App& app, Run& run);
void SetupInfo(CLI::App& app, Run& run);
void SetupEval(CLI::App& app, Run& run);
void SetupSlice(CLI::App& app, Run& run);
void SetupDemo(CLI::App& app, Run& run);
void SetupSimulate(CLI::App& app, Run& run);
void SetupMergeShards(CLI::App& app, Run& run);
void SetupRender(CLI::App& app, Run& run);
void SetupTable1(CLI::App& app, Run& run);
void SetupResample(CLI::App& app, Run& run);
void SetupCalibrate(CLI::App& app, Run& run);
void SetupCheck(CLI::App& app, Run& run);
void SetupImport(CLI::App& app, Run& run);
void SetupProcess(CLI::App& app, Run& run);
void SetupPlan(CLI::App& app, Run& run);
void SetupData(CLI::App& app, Run& run);
void SetupExport(CLI::App& app, Run& run);
void SetupIlluminance(CLI::App& app, Run& run);
void SetupView(CLI::App& app, Run& run);

// nfp merge-shards on resample shards (nfp resample --shard K/N): the light
// field .npy `output` and its companions, as nfp resample writes them.
int MergeResampleShards(const std::vector<std::string>& shards, const std::string& output, const std::string& json);

}  // namespace nfp::cli
