// `law`: the project's tool. Subcommands register themselves from *_commands.cc.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "common/core/process.h"
#include "tools/commands.h"

int main(int argc, char** argv) {
  law::core::UsePassiveOpenMp(argv);
  law::core::TuneProcessForPolicy();  // every command may run the policy (see process.h)
  CLI::App app{"law: language-aligned waypoint supervision for VLN-CE"};
  app.require_subcommand(1);
  law::tools::RegisterSceneCommands(app);
  law::tools::RegisterSimCommands(app);
  law::tools::RegisterDatasetCommands(app);
  law::tools::RegisterTrainCommands(app);
  law::tools::RegisterStoreCommands(app);
  law::tools::RegisterPlotCommands(app);
  law::tools::RegisterTopCommand(app);
  law::tools::RegisterExperimentCommands(app);
  law::tools::RegisterPretrainCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {  // the process's boundary: one line, exit 1, never std::terminate
    std::fprintf(stderr, "law: stopped by an unexpected error: %s\n", e.what());
    return 1;
  }
  return law::tools::ExitCode();
}
