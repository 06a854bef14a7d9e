// law-learner: the service's central process (learner/service.h).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "common/allocator/allocator.h"
#include "common/core/log.h"
#include "common/core/process.h"
#include "learner/service.h"

int main(int argc, char** argv) {
  law::core::UsePassiveOpenMp(argv);
  law::core::TuneProcessForPolicy();
  CLI::App app{"law-learner: ingests the actors' trajectories over DDS, trains, checkpoints, publishes weights"};
  std::string config;
  std::vector<std::string> overrides;
  law::learner::LearnerOptions opt;
  app.add_option("--config", config, "training config (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--run-dir", opt.run_dir, "run directory (store, checkpoints, logs, metrics)")->required();
  app.add_flag("--resume", opt.resume, "continue the run in --run-dir from its newest checkpoint");
  app.add_option("--set", overrides, "override a config key: section.key=value");
  app.add_option("--run", opt.run_name, "run name, the DDS topic prefix (default: the run directory's name)");
  app.add_option("--domain", opt.domain, "DDS domain id (default: the CYCLONEDDS_URI configuration's)");
  int metrics_port = -1;
  app.add_option("--metrics-port", metrics_port, "serve Prometheus metrics on this port (all interfaces)");
  app.add_option("--metrics-bind", opt.metrics_bind, "serve Prometheus metrics on HOST:PORT");
  CLI11_PARSE(app, argc, argv);
  if (metrics_port >= 0 && opt.metrics_bind.empty()) opt.metrics_bind = "0.0.0.0:" + std::to_string(metrics_port);
  law::core::InstallStopSignals();
  law::core::Logger("learner")->info("allocator: {}", law::allocator::Name());
  opt.self_exe = argv[0];
  auto cfg = law::config::TrainConfig::FromFile(config, overrides);
  if (!cfg.ok()) {
    std::fprintf(stderr, "law-learner: %s\n", cfg.status().ToString().c_str());
    return 1;
  }
  // The process's boundary: anything a part throws ends it with one line and
  // exit 1 (threads hand theirs to the main thread), never std::terminate.
  try {
    if (auto st = law::learner::RunLearner(*cfg, opt); !st.ok()) {
      std::fprintf(stderr, "law-learner: %s\n", st.ToString().c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "law-learner: stopped by an unexpected error: %s\n", e.what());
    return 1;
  }
  return 0;
}
