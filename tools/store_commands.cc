// `law store stats` and `law store list`: what a run's trajectory store holds,
// read-only (a torn tail or damaged records are reported, not cut).
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "common/config/train_config.h"
#include "common/core/text.h"
#include "common/store/trajectory.h"
#include "common/store/trajectory_store.h"
#include "learner/prefetch.h"
#include "learner/trainer.h"
#include "tools/commands.h"

namespace law::tools {
namespace {

using core::Status;

struct StoreArgs {
  std::string run_dir;
  bool json = false;
};

// Every record's key, in store order.
core::Result<std::vector<store::TrajectoryKey>> ReadKeys(const std::string& run_dir, uint64_t* bytes,
                                                         store::StoreScan* scan) {
  const std::string path = (std::filesystem::path(run_dir) / "trajectories.log").string();
  if (!std::filesystem::exists(path))
    return Status::NotFound("{}: no trajectory store (is '{}' a run directory?)", path, run_dir);
  std::vector<store::TrajectoryKey> keys;
  LAW_ASSIGN_OR_RETURN(auto s, store::TrajectoryStore::OpenReadOnly(path, &keys));
  *bytes = s.bytes();
  *scan = s.scan();
  return keys;
}

// The records training cannot use (learner/ingest.h CheckRecord against the
// run's RUN/config.yaml): their indices with why, in store order. nullopt
// without a config.yaml to check against.
core::Result<std::optional<std::vector<std::pair<size_t, std::string>>>> Unusable(const std::string& run_dir) {
  const auto dir = std::filesystem::path(run_dir);
  using Found = std::optional<std::vector<std::pair<size_t, std::string>>>;
  if (!std::filesystem::exists(dir / "config.yaml")) return Found();
  LAW_ASSIGN_OR_RETURN(auto cfg, config::TrainConfig::FromFile((dir / "config.yaml").string()));
  const learner::RecordContract contract = learner::TrainingContract(cfg);
  LAW_ASSIGN_OR_RETURN(auto s, store::TrajectoryStore::OpenReadOnly((dir / "trajectories.log").string()));
  std::vector<std::pair<size_t, std::string>> out;
  for (size_t i = 0; i < s.size(); ++i) {
    learner::SkippedRecord why;
    LAW_ASSIGN_OR_RETURN(auto e, learner::LoadEpisode(s, i, contract, &why));
    if (!e) out.emplace_back(i, why.why);
  }
  return Found(std::move(out));
}

Status RunStats(const StoreArgs& a) {
  uint64_t bytes = 0;
  store::StoreScan scan;
  LAW_ASSIGN_OR_RETURN(auto keys, ReadKeys(a.run_dir, &bytes, &scan));
  LAW_ASSIGN_OR_RETURN(auto unusable, Unusable(a.run_dir));
  std::set<store::TrajectoryKey> distinct(keys.begin(), keys.end());
  std::map<uint32_t, int> per_actor;
  std::map<uint64_t, int> per_version;
  std::map<int, int> per_iteration;
  for (const auto& k : keys) {
    per_actor[k.actor_id]++;
    per_version[k.policy_version]++;
    per_iteration[k.dagger_iteration]++;
  }
  nlohmann::json j{{"trajectories", keys.size()},
                   {"distinct_keys", distinct.size()},
                   {"duplicates", keys.size() - distinct.size()},
                   {"bytes", bytes},
                   {"torn_tail_bytes", scan.torn_tail_bytes},
                   {"damaged_records", scan.damaged_records},
                   {"damaged_bytes", scan.damaged_bytes}};
  // Records training leaves out: counted (null when the run has no config.yaml to check them against).
  j["unusable_records"] = unusable ? nlohmann::json(unusable->size()) : nlohmann::json(nullptr);
  if (unusable) {
    nlohmann::json first = nlohmann::json::array();
    for (size_t i = 0; i < std::min<size_t>(10, unusable->size()); ++i)
      first.push_back({{"index", (*unusable)[i].first}, {"why", core::Printable((*unusable)[i].second, 300)}});
    j["unusable_first"] = first;
  }
  auto counts = [](const auto& m) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [k, v] : m) o[std::to_string(k)] = v;
    return o;
  };
  j["per_actor"] = counts(per_actor);
  j["per_policy_version"] = counts(per_version);
  j["per_iteration"] = counts(per_iteration);
  if (a.json) {
    std::printf("%s\n", j.dump().c_str());
    return Status::Ok();
  }
  std::printf("trajectories   %zu (%zu distinct (actor, run, seq) keys, %zu duplicates)\nbytes          %llu\n",
              keys.size(), distinct.size(), keys.size() - distinct.size(), static_cast<unsigned long long>(bytes));
  std::printf("torn tail      %s\n",
              scan.torn_tail_bytes
                  ? fmt::format("{} bytes (cut when the learner opens the store)", scan.torn_tail_bytes).c_str()
                  : "none");
  std::printf("damaged        %s\n",
              scan.damaged_records
                  ? fmt::format("{} record(s), {} bytes (skipped)", scan.damaged_records, scan.damaged_bytes).c_str()
                  : "none");
  if (!unusable)
    std::printf("unusable       not checked (no config.yaml in the run directory)\n");
  else if (unusable->empty())
    std::printf("unusable       none (every record passes the training contract)\n");
  else
    std::printf("unusable       %zu record(s) training leaves out, the first: record %zu: %s\n", unusable->size(),
                unusable->front().first, core::Printable(unusable->front().second, 300).c_str());
  auto print = [](const char* name, const nlohmann::json& o) {
    std::printf("%-14s", name);
    for (auto it = o.begin(); it != o.end(); ++it) std::printf(" %s:%d", it.key().c_str(), it.value().get<int>());
    std::printf("\n");
  };
  print("per actor", j["per_actor"]);
  print("per version", j["per_policy_version"]);
  print("per iteration", j["per_iteration"]);
  return Status::Ok();
}

Status RunList(const StoreArgs& a) {
  uint64_t bytes = 0;
  store::StoreScan scan;
  LAW_ASSIGN_OR_RETURN(auto keys, ReadKeys(a.run_dir, &bytes, &scan));
  std::printf("# index iteration actor run seq policy_version episode_id\n");
  for (size_t i = 0; i < keys.size(); ++i) {
    const auto& k = keys[i];
    std::printf("%zu %d %u %016llx %llu %llu %s\n", i, k.dagger_iteration, k.actor_id,
                static_cast<unsigned long long>(k.run_id), static_cast<unsigned long long>(k.seq),
                static_cast<unsigned long long>(k.policy_version), k.episode_id.c_str());
  }
  return Status::Ok();
}

}  // namespace

void RegisterStoreCommands(CLI::App& app) {
  auto* store = app.add_subcommand("store", "inspect a run's trajectory store (read-only)");
  store->require_subcommand(1);
  auto sa = std::make_shared<StoreArgs>();
  auto* stats = store->add_subcommand("stats", "counts: trajectories, keys, duplicates, per actor/version/iteration");
  stats->add_option("--run-dir", sa->run_dir, "run directory")->required();
  stats->add_flag("--json", sa->json, "one JSON object");
  stats->callback([sa] { Finish(RunStats(*sa)); });
  auto la = std::make_shared<StoreArgs>();
  auto* list = store->add_subcommand("list", "one line per stored trajectory: its key and episode");
  list->add_option("--run-dir", la->run_dir, "run directory")->required();
  list->callback([la] { Finish(RunList(*la)); });
}

}  // namespace law::tools
