// Registration of `law` subcommands; each *_commands.cc adds one group.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/store/trajectory_store.h"

namespace law::tools {

void RegisterSceneCommands(CLI::App& app);
void RegisterSimCommands(CLI::App& app);
void RegisterDatasetCommands(CLI::App& app);
void RegisterTrainCommands(CLI::App& app);
void RegisterStoreCommands(CLI::App& app);
void RegisterPlotCommands(CLI::App& app);
void RegisterTopCommand(CLI::App& app);
void RegisterExperimentCommands(CLI::App& app);
void RegisterPretrainCommands(CLI::App& app);

// RUN_DIR/trajectories.log, read-only (an error naming the path when the directory
// holds no store); with `keys`, every record's key in store order.
core::Result<store::TrajectoryStore> OpenRunStore(const std::string& run_dir,
                                                  std::vector<store::TrajectoryKey>* keys = nullptr);

// Records the outcome of the command that ran (printed to stderr if an error).
void Finish(const core::Status& status);
int ExitCode();

}  // namespace law::tools
