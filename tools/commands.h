// Registration of `law` subcommands; each *_commands.cc adds one group.
#pragma once

#include <CLI/CLI.hpp>

#include "common/core/status.h"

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

// Records the outcome of the command that ran (printed to stderr if an error).
void Finish(const core::Status& status);
int ExitCode();

}  // namespace law::tools
