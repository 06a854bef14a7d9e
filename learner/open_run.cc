#include "learner/open_run.h"

#include "common/core/log.h"
#include "common/core/rng.h"

namespace law::learner {

core::Result<OpenedRun> OpenRun(const config::TrainConfig& cfg, const std::string& run_dir, bool resume, bool direct_io,
                                const std::string& device) {
  auto log = core::Logger("learner");
  OpenedRun r;
  LAW_ASSIGN_OR_RETURN(RunDir rd, RunDir::Open(run_dir, resume));
  r.dir = std::make_unique<RunDir>(std::move(rd));
  LAW_ASSIGN_OR_RETURN(store::TrajectoryStore st,
                       store::TrajectoryStore::Open(r.dir->store_path(), &r.keys, direct_io));
  r.store = std::make_unique<store::TrajectoryStore>(std::move(st));
  if (auto what = r.store->scan().Describe(); !what.empty()) log->warn("{}: {}", r.dir->store_path(), what);
  LAW_ASSIGN_OR_RETURN(r.policy, policy::Policy::Create(cfg.policy, core::DeriveSeed(cfg.seed, "policy-init"), device));
  if (device != "cpu") log->info("training on {}", device);
  r.checkpointer = std::make_unique<Checkpointer>(r.dir->checkpoints_dir(), cfg.keep_checkpoints);
  LAW_ASSIGN_OR_RETURN(r.state, StartState(*r.checkpointer, r.dir->run_id(), cfg.seed, resume, *r.policy, *r.store));
  if (auto st = CompleteTrainLog(*r.dir, r.state); !st.ok()) log->warn("{}", st.ToString());
  LAW_RETURN_IF_ERROR(r.dir->WriteConfig(cfg.ToYaml()));
  return r;
}

}  // namespace law::learner
