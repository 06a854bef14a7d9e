// law-actor: a collecting (or, with --eval, an evaluating) process of the service (actor/service.h).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "actor/service.h"
#include "common/core/process.h"

int main(int argc, char** argv) {
  law::core::UsePassiveOpenMp(argv);
  law::core::TuneProcessForPolicy();
  CLI::App app{"law-actor: steps simulators, labels every state with the oracle, streams trajectories to the learner"};
  std::string config;
  std::vector<std::string> overrides;
  law::actor::ActorOptions opt;
  app.add_option("--config", config, "training config (YAML): dataset, collection sizes, seed")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--run-dir", opt.run_dir, "run directory (metrics are written to RUN/metrics/)");
  app.add_option("--actor-id", opt.actor_id, "this actor's id, unique in the run")->required();
  app.add_option("--set", overrides, "override a config key: section.key=value");
  app.add_option("--run", opt.run_name, "run name, the DDS topic prefix (default: the run directory's name)");
  app.add_option("--domain", opt.domain, "DDS domain id (default: the CYCLONEDDS_URI configuration's)");
  app.add_option("--eval", opt.eval_split, "evaluate every new weights version on this split instead of collecting");
  app.add_option("--eval-episodes", opt.eval_episodes, "with --eval: the split's first N episodes (0 = all)");
  CLI11_PARSE(app, argc, argv);
  law::core::InstallStopSignals();
  auto cfg = law::config::TrainConfig::FromFile(config, overrides);
  if (!cfg.ok()) {
    std::fprintf(stderr, "law-actor: %s\n", cfg.status().ToString().c_str());
    return 1;
  }
  // The process's boundary: anything a part throws ends it with one line and
  // exit 1 (threads hand theirs to the main thread), never std::terminate.
  try {
    if (auto st = law::actor::RunActor(*cfg, opt); !st.ok()) {
      std::fprintf(stderr, "law-actor: %s\n", st.ToString().c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "law-actor: stopped by an unexpected error: %s\n", e.what());
    return 1;
  }
  return 0;
}
