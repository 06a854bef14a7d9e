#include "learner/checkpointer.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/core/log.h"

namespace law::learner {

core::Status Checkpointer::Save(const store::Checkpoint& c) { return store::SaveCheckpoint(dir_, c, keep_); }

core::Result<store::Checkpoint> Checkpointer::LoadLatest() {
  skipped_.clear();
  auto c = store::LoadLatestCheckpoint(dir_, &skipped_);
  for (const auto& s : skipped_) core::Logger("learner")->warn("skipping damaged checkpoint: {}", s);
  return c;
}

core::Result<store::Checkpoint> StartState(Checkpointer& checkpointer, uint64_t run_id, uint64_t seed, bool resume,
                                           policy::Policy& policy, const store::TrajectoryStore& store) {
  auto log = core::Logger("learner");
  store::Checkpoint state;
  state.seed = seed;
  state.run_id = run_id;
  if (!resume) return state;
  auto latest = checkpointer.LoadLatest();
  if (latest.status().code() == core::StatusCode::kNotFound) {
    log->info("no checkpoint in {}: starting at iteration 0 with the {} stored trajectories", checkpointer.dir(),
              store.size());
    return state;
  }
  if (!latest.ok()) return latest.status();
  if (latest->run_id != run_id)
    return core::Status::Corruption("{}: checkpoint {} belongs to run {:016x}, the run dir to run {:016x}",
                                    checkpointer.dir(), latest->iteration, latest->run_id, run_id);
  state = std::move(latest).value();
  LAW_RETURN_IF_ERROR(policy.ImportWeights(state.model).WithContext("resume"));
  LAW_RETURN_IF_ERROR(policy.ImportOptimizer(state.optimizer).WithContext("resume"));
  if (store.size() < state.dataset_episodes) {
    if (store.scan().damaged_records == 0)
      return core::Status::Corruption("{}: holds {} trajectories but checkpoint {} recorded {}", store.path(),
                                      store.size(), state.iteration, state.dataset_episodes);
    log->warn(
        "{}: holds {} trajectories, checkpoint {} recorded {}: damaged records were skipped, so the "
        "positions the checkpoint counts are shifted by up to {} (the lag and iteration bookkeeping of "
        "the records after them)",
        store.path(), store.size(), state.iteration, state.dataset_episodes, store.scan().damaged_records);
  }
  log->info("resuming run {:016x} after iteration {}: {} trajectories ({} since the checkpoint)", run_id,
            state.iteration, store.size(), store.size() - std::min<uint64_t>(store.size(), state.dataset_episodes));
  return state;
}

core::Status CompleteTrainLog(const RunDir& run_dir, const store::Checkpoint& state) {
  if (state.iteration == 0 || state.iteration_loss.size() < state.iteration) return core::Status::Ok();
  const int last = static_cast<int>(state.iteration) - 1;
  std::ifstream in(run_dir.path() + "/train_log.jsonl");
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.value("iteration", -1) == last) return core::Status::Ok();
  }
  core::Logger("learner")->info("train_log.jsonl lacks iteration {} (killed after its checkpoint): restored from it",
                                last);
  return run_dir.AppendLog(nlohmann::json{
      {"iteration", last},
      {"beta", state.beta},
      {"trained_records", state.trained_records},
      {"dataset", state.dataset_episodes},
      {"loss", state.iteration_loss[last]},
      {"policy_version", state.policy_version},
      {"from_checkpoint",
       true}}.dump());
}

void RecordIteration(store::Checkpoint& state, int it, double beta, size_t trained, const TrainReport& report,
                     const store::TrajectoryStore& store, const config::TrainConfig& config,
                     const policy::Policy& policy) {
  state.iteration = static_cast<uint64_t>(it + 1);
  state.beta = beta;
  state.dataset_episodes = store.size();
  state.store_bytes = store.bytes();
  state.trained_records = trained;
  state.train_updates += static_cast<uint64_t>(report.batches);
  state.policy_config_json = config.policy.ToJson();
  state.train_config_yaml = config.ToYaml();
  state.iteration_loss.push_back(report.loss);
  state.policy_version += 1;
  state.version_records.push_back(store.size());
  state.model = policy.ExportWeights();
  state.optimizer = policy.ExportOptimizer();
}

}  // namespace law::learner
