#include "learner/service.h"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>
#include <unordered_map>

#include "common/core/clock.h"
#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/log.h"
#include "common/core/process.h"
#include "common/core/rng.h"
#include "common/episodes/episode.h"
#include "common/monitor/metrics_log.h"
#include "common/store/trajectory_store.h"
#include "common/wire/dds.h"
#include "learner/checkpointer.h"
#include "learner/run_dir.h"
#include "learner/schedule.h"
#include "learner/trainer.h"

extern char** environ;

namespace law::learner {

using core::Result;
using core::Status;
using Clock = core::SteadyClock;

namespace {

enum Phase : uint8_t { kCollect = 0, kPause = 1, kStop = 2 };
enum LearnerPhase : uint8_t { kPhaseCollect = 0, kPhaseDrain = 1, kPhaseTrain = 2, kPhaseDone = 3 };
constexpr uint8_t kActorPaused = 3, kActorStopped = 5;

// Which of one actor's seqs are durable: all below the watermark, and `above`.
struct Ledger {
  uint64_t watermark = 0;
  std::set<uint64_t> above;
  bool Has(uint64_t seq) const { return seq < watermark || above.count(seq); }
  void Add(uint64_t seq) {
    above.insert(seq);
    while (!above.empty() && *above.begin() == watermark) {
      above.erase(above.begin());
      ++watermark;
    }
  }
};

struct ActorSeen {
  law_wire_ActorStatus status{};
  Clock::time_point last;
  bool silent = false;  // logged as silent (no status for 3 s), not yet back
  // Ingest counters since the last metrics line.
  uint64_t trajectories = 0, steps = 0;
  double lag_sum = 0;
};

// Interval statistics of a quantity (policy lag), reset by every metrics line.
struct MinMeanMax {
  double min = INFINITY, max = -INFINITY, sum = 0;
  uint64_t n = 0;
  void Add(double v) {
    min = std::min(min, v);
    max = std::max(max, v);
    sum += v;
    ++n;
  }
  nlohmann::json Json(const char* prefix, nlohmann::json& j) const {
    const std::string p = prefix;
    j[p + "_min"] = n ? min : 0.0;
    j[p + "_mean"] = n ? sum / n : 0.0;
    j[p + "_max"] = n ? max : 0.0;
    return j;
  }
};

class Learner {
 public:
  Learner(const TrainConfig& cfg, const LearnerOptions& opt) : cfg_(cfg), opt_(opt), schedule_(cfg) {}
  ~Learner() { StopThreads(); }
  Status Run();

 private:
  Status Open();
  Status OpenWire();
  void IngestLoop();
  void Ingest(const std::vector<wire::TrajectoryView>& batch, const std::vector<dds_instance_handle_t>& writers);
  // Who a writer speaks for: the actor id of its one "actor-<id>" partition
  // (wire::ActorPartition; with DDS Security only that actor's identity may
  // publish there). Cached per writer once its partitions are known.
  struct WriterId {
    std::optional<uint32_t> actor;
    std::string partitions;  // for messages
  };
  template <class T>
  WriterId IdentifyWriter(const wire::Reader<T>& r, dds_instance_handle_t w) {
    if (auto it = writer_ids_.find(w); it != writer_ids_.end()) return it->second;
    auto parts = r.WriterPartitions(w);
    if (!parts.ok()) return {std::nullopt, parts.status().message()};
    WriterId id{wire::ActorOfPartitions(*parts), fmt::format("'{}'", fmt::join(*parts, "', '"))};
    return writer_ids_.emplace(w, id).first->second;
  }
  // Whether a status or eval sample claiming `actor` came from that actor's
  // partition; if not it is dropped, logged once per writer and topic.
  template <class T>
  bool FromClaimedActor(const wire::Reader<T>& r, dds_instance_handle_t w, uint32_t actor) {
    const WriterId id = IdentifyWriter(r, w);
    if (id.actor == actor) return true;
    if (misattributed_logged_.insert({w, r.name()}).second)
      log_->warn("ignoring samples on {} that say actor {} from a writer in partition {} (logged once per writer)",
                 r.name(), actor, id.partitions);
    return false;
  }
  // Counts a refused trajectory and logs it once per sender (nullopt: a sample
  // too broken to say) and kind of error.
  void Refuse(std::optional<uint32_t> actor, const std::string& reason, const std::string& detail);
  // "actor N (state S, K unacked)", from its last status, for warnings.
  std::string DescribeActor(uint32_t id);
  void PublishAck(uint32_t actor);
  Status PublishWeights();
  Status PublishControl(uint8_t phase);
  nlohmann::json Metrics();
  bool WaitFor(const std::function<bool()>& done, double timeout_s, const std::string& waiting_for);
  std::vector<uint32_t> LiveActors();
  Status TrainAndCheckpoint(int it);
  void StopThreads();
  Status StartExporter();

  TrainConfig cfg_;
  LearnerOptions opt_;
  DaggerSchedule schedule_;
  std::shared_ptr<spdlog::logger> log_ = core::Logger("learner");
  std::unique_ptr<RunDir> rd_;
  std::unique_ptr<store::TrajectoryStore> store_;
  std::unique_ptr<Checkpointer> ckpt_;
  store::Checkpoint state_;
  std::unique_ptr<policy::Policy> policy_;
  std::unordered_map<std::string, std::string> episode_scene_;  // the split's episodes
  uint64_t incarnation_ = core::RandomId();
  std::string weights_;  // the published weights' bytes
  uint32_t weights_crc_ = 0;

  // DDS
  std::unique_ptr<wire::Participant> pp_;
  std::optional<wire::Reader<law_wire_Trajectory>> traj_in_;
  std::optional<wire::Reader<law_wire_ActorStatus>> status_in_;
  std::optional<wire::Reader<law_wire_EvalResult>> eval_in_;
  std::optional<wire::Writer<law_wire_Ack>> ack_out_;
  std::optional<wire::Writer<law_wire_Weights>> weights_out_;
  std::optional<wire::Writer<law_wire_Control>> control_out_;
  std::optional<wire::Writer<law_wire_LearnerStatus>> status_out_;
  std::optional<wire::WaitSet> ws_;

  // Shared between the ingest, status and schedule threads (mu_).
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<uint32_t, Ledger> ledger_;
  std::vector<int32_t> lag_;  // per stored record: learner version at arrival - record version
  std::map<uint32_t, ActorSeen> actors_;
  std::set<std::pair<std::optional<uint32_t>, std::string>> refused_logged_;
  std::set<std::pair<uint32_t, uint64_t>> evals_logged_;
  uint64_t refused_ = 0, duplicates_ = 0;
  std::map<dds_instance_handle_t, WriterId> writer_ids_;
  std::set<std::pair<dds_instance_handle_t, std::string>> misattributed_logged_;
  uint64_t iv_trajectories_ = 0, iv_steps_ = 0, iv_bytes_ = 0, iv_appends_ = 0;  // this metrics interval
  MinMeanMax iv_lag_;
  Clock::time_point iv_start_ = Clock::now();
  int iteration_ = 0;
  uint8_t phase_ = kPhaseCollect;
  size_t snapshot_ = 0;        // records the running training pass covers
  bool async_paused_ = false;  // async: the next iteration's episodes are in while training runs
  double last_loss_ = 0, last_train_rate_ = 0;
  Status ingest_error_;
  // The store refusing appends (a full disk): nothing is acked meanwhile.
  std::string store_error_;
  Clock::time_point store_error_since_, store_error_logged_;
  uint64_t store_refused_batches_ = 0;

  std::atomic<bool> stop_threads_{false};
  std::thread ingest_thread_;
  std::unique_ptr<monitor::MetricsLog> metrics_;
  pid_t exporter_pid_ = 0;  // law-metrics-exporter (--metrics-port)
};

Status Learner::Open() {
  LAW_ASSIGN_OR_RETURN(RunDir rd, RunDir::Open(opt_.run_dir, opt_.resume));
  rd_ = std::make_unique<RunDir>(std::move(rd));
  if (opt_.run_name.empty()) opt_.run_name = wire::RunNameFrom(std::filesystem::path(opt_.run_dir).filename());
  LAW_RETURN_IF_ERROR(wire::CheckRunName(opt_.run_name));
  {
    LAW_ASSIGN_OR_RETURN(episodes::Split split, episodes::LoadSplit(cfg_.dataset_dir, cfg_.split));
    for (const auto& e : split.data.episodes) episode_scene_[e.episode_id] = e.scene_id;
  }
  std::vector<store::TrajectoryKey> keys;
  LAW_ASSIGN_OR_RETURN(store::TrajectoryStore st,
                       store::TrajectoryStore::Open(rd_->store_path(), &keys, cfg_.store_direct_io));
  store_ = std::make_unique<store::TrajectoryStore>(std::move(st));
  if (auto what = store_->scan().Describe(); !what.empty()) log_->warn("{}: {}", rd_->store_path(), what);
  log_->info("{}: appends {}", rd_->store_path(), store_->direct_io() ? "with O_DIRECT" : "through the page cache");
  // Only the learner trains on service.device; actors act on the CPU (the weights bytes are CPU tensors).
  LAW_ASSIGN_OR_RETURN(policy_,
                       policy::Policy::Create(cfg_.policy, core::DeriveSeed(cfg_.seed, "policy-init"), cfg_.device));
  if (cfg_.device != "cpu") log_->info("training on {}", cfg_.device);
  ckpt_ = std::make_unique<Checkpointer>(rd_->checkpoints_dir(), cfg_.keep_checkpoints);
  LAW_ASSIGN_OR_RETURN(state_, StartState(*ckpt_, rd_->run_id(), cfg_.seed, opt_.resume, *policy_, *store_));
  if (auto st = CompleteTrainLog(*rd_, state_); !st.ok()) log_->warn("{}", st.ToString());
  // What is durable, per actor of this run, and each record's lag at arrival
  // (the learner's version then: how many versions were published before it).
  lag_.reserve(keys.size());
  for (size_t r = 0; r < keys.size(); ++r) {
    const auto& k = keys[r];
    if (k.run_id == rd_->run_id()) ledger_[k.actor_id].Add(k.seq);
    const auto version =
        static_cast<int64_t>(std::upper_bound(state_.version_records.begin(), state_.version_records.end(), r) -
                             state_.version_records.begin());
    lag_.push_back(static_cast<int32_t>(version - static_cast<int64_t>(k.policy_version)));
  }
  iteration_ = static_cast<int>(state_.iteration);
  log_->info("run {:016x} ('{}'): {} trajectories stored, iteration {}, weights version {}", rd_->run_id(),
             opt_.run_name, store_->size(), state_.iteration, state_.policy_version);
  LAW_RETURN_IF_ERROR(rd_->WriteConfig(cfg_.ToYaml()));
  return Status::Ok();
}

Status Learner::OpenWire() {
  LAW_ASSIGN_OR_RETURN(pp_, wire::Participant::Create(opt_.domain, opt_.run_name));
  LAW_ASSIGN_OR_RETURN(traj_in_, wire::Reader<law_wire_Trajectory>::Create(*pp_, wire::kAnyActorPartition));
  LAW_ASSIGN_OR_RETURN(status_in_, wire::Reader<law_wire_ActorStatus>::Create(*pp_, wire::kAnyActorPartition));
  LAW_ASSIGN_OR_RETURN(eval_in_, wire::Reader<law_wire_EvalResult>::Create(*pp_, wire::kAnyActorPartition));
  LAW_ASSIGN_OR_RETURN(ack_out_, wire::Writer<law_wire_Ack>::Create(*pp_));
  LAW_ASSIGN_OR_RETURN(weights_out_, wire::Writer<law_wire_Weights>::Create(*pp_));
  LAW_ASSIGN_OR_RETURN(control_out_, wire::Writer<law_wire_Control>::Create(*pp_));
  LAW_ASSIGN_OR_RETURN(status_out_, wire::Writer<law_wire_LearnerStatus>::Create(*pp_));
  LAW_ASSIGN_OR_RETURN(ws_, wire::WaitSet::Create(*pp_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*traj_in_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*status_in_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*eval_in_));
  // A restarted actor continues from what is durable: every known actor's
  // state is published before anything else (transient-local).
  std::lock_guard lock(mu_);
  for (const auto& [actor, l] : ledger_) PublishAck(actor);
  return Status::Ok();
}

// Caller holds mu_.
void Learner::PublishAck(uint32_t actor) {
  const Ledger& l = ledger_[actor];
  std::vector<uint64_t> above(l.above.begin(), l.above.end());
  law_wire_Ack a{};
  a.actor_id = actor;
  a.run_id = rd_->run_id();
  a.learner_incarnation = incarnation_;
  a.watermark = l.watermark;
  a.above = {static_cast<uint32_t>(above.size()), static_cast<uint32_t>(above.size()), above.data(), false};
  if (auto st = ack_out_->Write(a); !st.ok()) log_->warn("ack to actor {}: {}", actor, st.ToString());
}

void Learner::Refuse(std::optional<uint32_t> actor, const std::string& reason, const std::string& detail) {
  ++refused_;
  // Once per sender and kind of error (the message without its numbers).
  std::string kind = reason + ":";
  for (char c : detail)
    if (!std::isdigit(static_cast<unsigned char>(c))) kind += c;
  if (refused_logged_.insert({actor, kind}).second)
    log_->warn("refused a trajectory from {} ({}): {} (logged once per sender and kind)",
               actor ? fmt::format("actor {}", *actor) : std::string("a sender it does not name"), reason, detail);
}

std::string Learner::DescribeActor(uint32_t id) {
  const auto& st = actors_[id].status;
  return fmt::format("actor {} (state {}, {} unacked)", id, st.state, st.outbox);
}

// Validates a batch of samples, appends the accepted ones with one fdatasync,
// then acks each sender once. Caller holds mu_.
void Learner::Ingest(const std::vector<wire::TrajectoryView>& batch,
                     const std::vector<dds_instance_handle_t>& writers) {
  struct Accepted {
    const wire::TrajectoryView* s;
    size_t steps;
    uint64_t version;
  };
  std::vector<Accepted> accepted;
  std::set<std::pair<uint32_t, uint64_t>> in_batch;
  std::set<uint32_t> ack_to;
  for (size_t i = 0; i < batch.size(); ++i) {
    const wire::TrajectoryView& s = batch[i];
    const std::string_view bytes = s.record;
    if (const WriterId who = IdentifyWriter(*traj_in_, writers[i]); who.actor != s.actor_id) {
      Refuse(s.actor_id, "identity",
             fmt::format("the sample says actor {}, its writer publishes in partition {} (actor {}'s is '{}')",
                         s.actor_id, who.partitions, s.actor_id, wire::ActorPartition(s.actor_id)));
      continue;
    }
    if (s.run_id != rd_->run_id()) {
      Refuse(s.actor_id, "run", fmt::format("run id {:016x}, this run is {:016x}", s.run_id, rd_->run_id()));
      continue;
    }
    if (bytes.size() > cfg_.max_record_bytes) {
      Refuse(s.actor_id, "oversized",
             fmt::format("{} bytes, service.max_record_bytes is {}", bytes.size(), cfg_.max_record_bytes));
      continue;
    }
    if (ledger_[s.actor_id].Has(s.seq) || in_batch.count({s.actor_id, s.seq})) {
      ++duplicates_;
      ack_to.insert(s.actor_id);  // the actor missed the ack: tell it again
      continue;
    }
    auto checked = store::ValidateTrajectory(bytes, fmt::format("actor {} seq {}", s.actor_id, s.seq));
    if (!checked.ok()) {
      Refuse(s.actor_id, "malformed", checked.status().ToString());
      continue;
    }
    const store::TrajectoryRecord* rec = &checked->header;
    if (rec->actor_id != s.actor_id || rec->run_id != s.run_id || rec->seq != s.seq ||
        rec->policy_version != s.policy_version) {
      Refuse(s.actor_id, "header",
             fmt::format("sample says actor {} seq {} version {}, its record actor {} seq {} version {}", s.actor_id,
                         s.seq, s.policy_version, rec->actor_id, rec->seq, rec->policy_version));
      continue;
    }
    auto ep = episode_scene_.find(rec->episode_id);
    if (ep == episode_scene_.end() || ep->second != rec->scene_id) {
      Refuse(s.actor_id, "episode",
             fmt::format("episode '{}' in scene '{}' is not in {} split '{}'", rec->episode_id, rec->scene_id,
                         cfg_.dataset_dir, cfg_.split));
      continue;
    }
    if (rec->depth_size != cfg_.policy.depth_size || rec->rgb_size != cfg_.policy.rgb_size) {
      Refuse(s.actor_id, "sensors",
             fmt::format("depth {} rgb {}, the policy takes depth {} rgb {}", rec->depth_size, rec->rgb_size,
                         cfg_.policy.depth_size, cfg_.policy.rgb_size));
      continue;
    }
    if (rec->policy_version > state_.policy_version) {
      Refuse(s.actor_id, "version",
             fmt::format("policy version {}, newer than the learner's {}", rec->policy_version, state_.policy_version));
      continue;
    }
    in_batch.insert({s.actor_id, s.seq});
    accepted.push_back({&s, checked->steps, rec->policy_version});
  }
  if (!accepted.empty()) {
    std::vector<std::string_view> payloads;
    for (const auto& a : accepted) payloads.push_back(a.s->record);
    if (auto st = store_->AppendBatch(payloads); !st.ok()) {
      // Nothing of the batch is acked: the actors keep it and send it again,
      // and the run goes on once the store takes writes (a full disk freed).
      const auto now = Clock::now();
      if (store_error_.empty()) store_error_since_ = now;
      if (store_error_.empty() || core::SecondsSince(store_error_logged_) > 30) {
        log_->error(
            "the store refuses appends: {}. Nothing is acked meanwhile; the actors hold their trajectories "
            "and send them again (logged every 30 s while it lasts)",
            st.ToString());
        store_error_logged_ = now;
      }
      store_error_ = st.ToString();
      ++store_refused_batches_;
      return;
    }
    if (!store_error_.empty()) {
      log_->info("the store takes appends again after {:.0f} s ({} batches refused meanwhile)",
                 core::SecondsSince(store_error_since_), store_refused_batches_);
      store_error_.clear();
    }
    ++iv_appends_;
  }
  for (const auto& acc : accepted) {
    core::CrashPoint("ingest.appended");
    const auto& s = *acc.s;
    ledger_[s.actor_id].Add(s.seq);
    const double lag = static_cast<double>(state_.policy_version - acc.version);
    lag_.push_back(static_cast<int32_t>(lag));
    iv_lag_.Add(lag);
    ++iv_trajectories_;
    iv_steps_ += acc.steps;
    iv_bytes_ += s.record.size();
    auto& a = actors_[s.actor_id];
    ++a.trajectories;
    a.steps += acc.steps;
    a.lag_sum += lag;
    ack_to.insert(s.actor_id);
  }
  for (uint32_t actor : ack_to) PublishAck(actor);
  // Async: actors collect the next iteration's episodes while this one trains,
  // up to update_size of them; then they pause until the new weights.
  if (cfg_.mode == "async" && phase_ == kPhaseTrain && !async_paused_ &&
      schedule_.CollectionComplete(static_cast<int>(store_->size() - snapshot_))) {
    async_paused_ = true;
    if (auto st = PublishControl(kPause); !st.ok()) log_->warn("pause: {}", st.ToString());
  }
}

void Learner::IngestLoop() {
  while (!stop_threads_) {
    ws_->Wait(0.2);
    std::unique_lock lock(mu_);
    // In place (dds_takecdr): the records are validated and stored from DDS's
    // receive buffers, without a deserialised copy.
    auto n = wire::TakeTrajectories(
        *traj_in_, [&](const std::vector<wire::TrajectoryView>& b, const std::vector<dds_instance_handle_t>& w,
                       const std::vector<std::string>& errors) {
          // Cyclone checks a sample's CDR on receipt: not seen so far.
          for (const auto& e : errors) Refuse(std::nullopt, "malformed", e);
          if (!b.empty()) Ingest(b, w);
        });
    auto m = status_in_->Take([&](const law_wire_ActorStatus& s, dds_instance_handle_t w) {
      if (s.run_id != rd_->run_id() && s.run_id != 0) return;
      if (!FromClaimedActor(*status_in_, w, s.actor_id)) return;
      const bool fresh = !actors_.count(s.actor_id) || actors_[s.actor_id].status.incarnation != s.incarnation;
      auto& a = actors_[s.actor_id];
      a.status = s;
      a.last = Clock::now();
      if (a.silent && !fresh) log_->info("actor {} is back", s.actor_id);
      a.silent = false;
      if (fresh && !s.eval_actor) {
        log_->info("actor {} joined (incarnation {:016x})", s.actor_id, s.incarnation);
        PublishAck(s.actor_id);  // where it continues (watermark 0 for a new one)
      }
    });
    auto e = eval_in_->Take([&](const law_wire_EvalResult& r, dds_instance_handle_t w) {
      if (r.run_id != rd_->run_id() || !FromClaimedActor(*eval_in_, w, r.actor_id) ||
          !evals_logged_.insert({r.actor_id, r.policy_version}).second)
        return;
      nlohmann::json j = {{"t", core::UnixSeconds()},
                          {"policy_version", r.policy_version},
                          {"iteration", r.iteration},
                          {"split", r.split},
                          {"episodes", r.episodes},
                          {"tl", r.tl},
                          {"ne", r.ne},
                          {"os", r.os},
                          {"sr", r.sr},
                          {"spl", r.spl},
                          {"ndtw", r.ndtw},
                          {"sdtw", r.sdtw},
                          {"wa", r.wa}};
      if (auto st = rd_->AppendLine("eval.jsonl", j.dump()); !st.ok())
        log_->warn("the evaluation of version {} is not in eval.jsonl: {}", r.policy_version, st.ToString());
      log_->info("eval of version {} on {} ({} episodes): SR {:.3f} SPL {:.3f} nDTW {:.3f}", r.policy_version, r.split,
                 r.episodes, r.sr, r.spl, r.ndtw);
    });
    for (auto* r : {&n, &m, &e})
      if (!r->ok() && ingest_error_.ok()) ingest_error_ = r->status();
    // An actor whose status stopped (stuck, partitioned, killed) is not waited for.
    for (auto& [id, a] : actors_)
      if (!a.silent && a.status.state != kActorStopped && core::SecondsSince(a.last) > 3.0) {
        a.silent = true;
        log_->warn(
            "actor {} silent for 3 s (stuck, cut off or gone; last state {}, {} unacked): not waited for "
            "until it is back",
            id, a.status.state, a.status.outbox);
      }
    lock.unlock();
    cv_.notify_all();
  }
}

Status Learner::PublishWeights() {
  weights_ = policy_->ExportWeights();
  weights_crc_ = core::Crc32(weights_);
  const std::string cfg_json = cfg_.policy.ToJson();
  law_wire_Weights w{};
  w.run_id = rd_->run_id();
  w.version = state_.policy_version;
  w.iteration = static_cast<uint32_t>(state_.iteration);
  w.policy_config_json = wire::BorrowString(cfg_json);
  w.state_crc = weights_crc_;
  w.state = wire::BorrowBytes(weights_);
  // Readers that are behind hold the write back: retry (bounded) rather than lose the version.
  Status st;
  for (int i = 0; i < 30; ++i) {
    st = weights_out_->Write(w);
    if (st.code() != core::StatusCode::kUnavailable) break;
  }
  LAW_RETURN_IF_ERROR(st);
  log_->info("published weights version {} ({} bytes, crc {:08x})", state_.policy_version, weights_.size(),
             weights_crc_);
  return Status::Ok();
}

Status Learner::PublishControl(uint8_t phase) {
  const std::string sup = schedule_.Supervision(iteration_);
  law_wire_Control c{};
  c.wire_version = wire::kWireVersion;
  c.run_id = rd_->run_id();
  c.learner_incarnation = incarnation_;
  c.iteration = static_cast<uint32_t>(iteration_);
  c.beta = schedule_.Beta(iteration_);
  c.supervision = wire::BorrowString(sup);
  c.policy_version = state_.policy_version;
  c.phase = phase;
  c.async_mode = cfg_.mode == "async";
  c.iterations = static_cast<uint32_t>(cfg_.iterations);
  return control_out_->Write(c);
}

std::vector<uint32_t> Learner::LiveActors() {
  std::vector<uint32_t> out;
  for (const auto& [id, a] : actors_)
    if (!a.status.eval_actor && core::SecondsSince(a.last) < 3.0 && a.status.state != kActorStopped) out.push_back(id);
  return out;
}

nlohmann::json Learner::Metrics() {
  std::lock_guard lock(mu_);
  const double dt = std::max(1e-3, core::SecondsSince(iv_start_));
  nlohmann::json j = {{"process", "learner"},
                      {"iteration", iteration_},
                      {"beta", schedule_.Beta(std::min(iteration_, cfg_.iterations - 1))},
                      {"phase", phase_ == kPhaseTrain   ? "train"
                                : phase_ == kPhaseDone  ? "done"
                                : phase_ == kPhaseDrain ? "drain"
                                                        : "collect"},
                      {"policy_version", state_.policy_version},
                      {"ingest_trajectories_per_s", iv_trajectories_ / dt},
                      {"ingest_steps_per_s", iv_steps_ / dt},
                      {"ingest_records_per_append",
                       iv_appends_ ? static_cast<double>(iv_trajectories_) / static_cast<double>(iv_appends_) : 0.0},
                      {"ingest_mb_per_s", iv_bytes_ / dt / 1e6},
                      {"stored", store_->size()},
                      {"store_bytes", store_->bytes()},
                      {"collected", store_->size() - state_.trained_records},
                      {"refused", refused_},
                      {"duplicates", duplicates_},
                      {"store_error", store_error_},
                      {"store_refused_batches", store_refused_batches_},
                      {"train_samples_per_s", last_train_rate_},
                      {"loss", last_loss_}};
  iv_lag_.Json("lag", j);
  nlohmann::json actors = nlohmann::json::object();
  for (auto& [id, a] : actors_) {
    if (core::SecondsSince(a.last) > 10) continue;
    actors[std::to_string(id)] = {{"steps_per_s", a.status.steps_per_s},
                                  {"trajectories_per_s", a.trajectories / dt},
                                  {"lag_mean", a.trajectories ? a.lag_sum / a.trajectories : 0.0},
                                  {"outbox", a.status.outbox},
                                  {"policy_version", a.status.policy_version},
                                  {"eval", a.status.eval_actor}};
    a.trajectories = a.steps = 0;
    a.lag_sum = 0;
  }
  j["actors"] = actors;
  j["rss_mb"] = monitor::ResidentMemoryMb();
  // The same numbers on the status topic.
  law_wire_LearnerStatus s{};
  s.wire_version = wire::kWireVersion;
  s.incarnation = incarnation_;
  s.run_id = rd_->run_id();
  s.iteration = static_cast<uint32_t>(iteration_);
  s.iterations = static_cast<uint32_t>(cfg_.iterations);
  s.beta = j["beta"];
  s.phase = phase_;
  s.policy_version = state_.policy_version;
  s.stored = store_->size();
  s.store_bytes = store_->bytes();
  s.collected = j["collected"];
  s.update_size = static_cast<uint32_t>(cfg_.update_size);
  s.ingest_trajectories_per_s = j["ingest_trajectories_per_s"];
  s.ingest_steps_per_s = j["ingest_steps_per_s"];
  s.ingest_mb_per_s = j["ingest_mb_per_s"];
  s.train_samples_per_s = last_train_rate_;
  s.loss = last_loss_;
  s.refused = refused_;
  s.duplicates = duplicates_;
  s.lag_min = j["lag_min"];
  s.lag_mean = j["lag_mean"];
  s.lag_max = j["lag_max"];
  s.rss_mb = j["rss_mb"];
  (void)status_out_->Write(s);
  iv_trajectories_ = iv_steps_ = iv_bytes_ = iv_appends_ = 0;
  iv_lag_ = {};
  iv_start_ = Clock::now();
  return j;
}

// Waits (on the ingest thread's notifications) until done() holds, the
// timeout passes (false), or a stop signal arrives (false); logs every 10 s.
bool Learner::WaitFor(const std::function<bool()>& done, double timeout_s, const std::string& waiting_for) {
  const auto t0 = Clock::now();
  auto last_log = t0;
  std::unique_lock lock(mu_);
  while (!done()) {
    if (core::StopRequested() || !ingest_error_.ok() || (timeout_s >= 0 && core::SecondsSince(t0) > timeout_s))
      return false;
    cv_.wait_for(lock, std::chrono::milliseconds(250));
    if (core::SecondsSince(last_log) > 10) {
      log_->info("waiting for {} ({:.0f} s; {} live actors)", waiting_for, core::SecondsSince(t0), LiveActors().size());
      last_log = Clock::now();
    }
  }
  return true;
}

Status Learner::TrainAndCheckpoint(int it) {
  size_t n;
  std::vector<uint8_t> exclude;
  {
    std::lock_guard lock(mu_);
    phase_ = kPhaseTrain;
    n = snapshot_ = store_->size();
    async_paused_ = false;
    exclude.assign(n, 0);
    if (cfg_.mode == "async" && cfg_.max_policy_lag >= 0)
      for (size_t r = 0; r < n; ++r) exclude[r] = lag_[r] > cfg_.max_policy_lag;
  }
  const auto t0 = Clock::now();
  Trainer trainer(*policy_, cfg_);
  uint64_t steps = 0;
  trainer.OnStep([&](const policy::TrainStats& st) {
    steps += static_cast<uint64_t>(st.steps);
    std::lock_guard lock(mu_);
    last_loss_ = st.loss;
    last_train_rate_ = steps / std::max(1e-6, core::SecondsSince(t0));
  });
  LAW_ASSIGN_OR_RETURN(TrainReport tr, trainer.TrainIteration(*store_, it, &exclude));
  const double seconds = core::SecondsSince(t0);
  {
    std::lock_guard lock(mu_);
    last_loss_ = tr.loss;
    last_train_rate_ = static_cast<double>(tr.samples) / std::max(1e-6, seconds);
    RecordIteration(state_, it, schedule_.Beta(it), n, tr, *store_, cfg_, *policy_);
  }
  // A checkpoint that cannot be written (a full disk) is retried, not given
  // up: the iteration's training is in it.
  for (auto logged = Clock::time_point{};;) {
    auto st = ckpt_->Save(state_);
    if (st.ok()) break;
    if (core::StopRequested()) return st;
    if (core::SecondsSince(logged) > 30) {
      log_->error("checkpoint {} not written: {}. Retrying every 5 s (logged every 30 s while it lasts)",
                  state_.iteration, st.ToString());
      logged = Clock::now();
    }
    for (int i = 0; i < 50 && !core::StopRequested(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (auto st = rd_->AppendLog(nlohmann::json{
          {"iteration", it},
          {"beta", state_.beta},
          {"supervision", schedule_.Supervision(it)},
          {"trained_records", n},
          {"excluded_stale", tr.excluded},
          {"dataset", state_.dataset_episodes},
          {"loss", tr.loss},
          {"accuracy", tr.accuracy},
          {"train_seconds", seconds},
          {"policy_version",
           state_.policy_version}}.dump());
      !st.ok())
    log_->warn("train log line of iteration {} not written (the checkpoint has it): {}", it, st.ToString());
  log_->info(
      "iteration {}: trained on {} trajectories ({} excluded as older than max_policy_lag {}), loss {:.4f}, "
      "accuracy {:.3f}, {:.1f} s; checkpoint {}",
      it, tr.records, tr.excluded, cfg_.max_policy_lag, tr.loss, tr.accuracy, seconds, state_.iteration);
  if (auto st = rd_->PlotTraining(state_.iteration_loss, {}); !st.ok())
    log_->warn("training plot not written: {}", st.ToString());
  return Status::Ok();
}

void Learner::StopThreads() {
  stop_threads_ = true;
  if (ws_) ws_->Wake();
  if (ingest_thread_.joinable()) ingest_thread_.join();
  if (metrics_) (void)metrics_->Stop();
  if (exporter_pid_ > 0) {
    kill(exporter_pid_, SIGTERM);
    waitpid(exporter_pid_, nullptr, 0);
    exporter_pid_ = 0;
  }
}

// --metrics-port: the Prometheus endpoint is a child process serving the
// newest metrics line (see metrics_exporter_main.cc for why not this process).
Status Learner::StartExporter() {
  if (opt_.metrics_bind.empty()) return Status::Ok();
  const std::string exe = (std::filesystem::path(opt_.self_exe).parent_path() / "law-metrics-exporter").string();
  std::vector<std::string> args = {exe, "--file", rd_->path() + "/metrics/learner.jsonl", "--bind", opt_.metrics_bind};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  if (int err = posix_spawn(&exporter_pid_, exe.c_str(), nullptr, nullptr, argv.data(), environ); err != 0)
    return Status::Unavailable("cannot start {} for --metrics-port: {}", exe, std::strerror(err));
  log_->info("Prometheus metrics on http://{}/metrics (law-metrics-exporter, pid {})", opt_.metrics_bind,
             exporter_pid_);
  return Status::Ok();
}

Status Learner::Run() {
  LAW_RETURN_IF_ERROR(Open());
  LAW_RETURN_IF_ERROR(OpenWire());
  ingest_thread_ = std::thread([this] { IngestLoop(); });
  LAW_ASSIGN_OR_RETURN(
      metrics_, monitor::MetricsLog::Start(rd_->path() + "/metrics/learner.jsonl", [this] { return Metrics(); }));
  LAW_RETURN_IF_ERROR(StartExporter());
  LAW_RETURN_IF_ERROR(PublishWeights());
  const bool sync = cfg_.mode == "sync";
  auto interrupted = [&]() -> Status {
    std::lock_guard lock(mu_);
    if (!ingest_error_.ok()) return ingest_error_;
    log_->info("stopped by a signal at iteration {}; continue with --resume", iteration_);
    return Status::Ok();
  };
  while (!schedule_.Finished(iteration_)) {
    {
      std::lock_guard lock(mu_);
      phase_ = kPhaseCollect;
    }
    LAW_RETURN_IF_ERROR(PublishControl(kCollect));
    log_->info("iteration {}: collecting {} episodes (beta {:.3f}, {}, {} mode)", iteration_, cfg_.update_size,
               schedule_.Beta(iteration_), schedule_.Supervision(iteration_), cfg_.mode);
    const bool collected =
        WaitFor([&] { return schedule_.CollectionComplete(static_cast<int>(store_->size() - state_.trained_records)); },
                -1, fmt::format("iteration {}'s {} episodes", iteration_, cfg_.update_size));
    if (!collected) return interrupted();
    if (sync) {
      {
        std::lock_guard lock(mu_);
        phase_ = kPhaseDrain;
      }
      LAW_RETURN_IF_ERROR(PublishControl(kPause));
      // The actors finish their running episodes and send them; training waits
      // until each live actor reports paused with an empty outbox.
      const bool drained = WaitFor(
          [&] {
            for (uint32_t id : LiveActors()) {
              const auto& s = actors_[id].status;
              if (s.state != kActorPaused || s.outbox != 0 || s.iteration != static_cast<uint32_t>(iteration_))
                return false;
            }
            return true;
          },
          cfg_.drain_seconds, "the actors to pause");
      if (core::StopRequested()) return interrupted();
      if (!drained) {
        std::lock_guard lock(mu_);
        std::vector<std::string> late;
        for (uint32_t id : LiveActors())
          if (const auto& st = actors_[id].status; st.state != kActorPaused || st.outbox != 0)
            late.push_back(DescribeActor(id));
        log_->warn(
            "training without the last episodes of {}: not paused with an empty outbox within "
            "service.drain_seconds = {} s; they are stored when they arrive",
            late.empty() ? std::string("actors that left") : fmt::format("{}", fmt::join(late, ", ")),
            cfg_.drain_seconds);
      }
    }
    LAW_RETURN_IF_ERROR(TrainAndCheckpoint(iteration_));
    {
      std::lock_guard lock(mu_);
      ++iteration_;
    }
    LAW_RETURN_IF_ERROR(PublishWeights());
  }
  {
    std::lock_guard lock(mu_);
    phase_ = kPhaseDone;
  }
  LAW_RETURN_IF_ERROR(PublishControl(kStop));
  log_->info("schedule done ({} iterations, {} trajectories): stop published, waiting for the actors to flush",
             cfg_.iterations, store_->size());
  // Each actor finishes its running episodes, sends them, waits for their acks
  // and reports stopped (a slow one may take a while): wait for that, within
  // service.flush_seconds; an actor silent for 3 s is not waited for.
  if (!WaitFor([&] { return LiveActors().empty(); }, cfg_.flush_seconds, "the actors to flush") &&
      !core::StopRequested()) {
    std::lock_guard lock(mu_);
    std::vector<std::string> left;
    for (uint32_t id : LiveActors()) left.push_back(DescribeActor(id));
    log_->warn("stopping before {} flushed within service.flush_seconds = {} s: what it sends later is not stored",
               fmt::join(left, ", "), cfg_.flush_seconds);
  }
  // The evaluation actors' metrics of the final weights belong in this run's eval.jsonl.
  WaitFor(
      [&] {
        for (const auto& [id, a] : actors_)
          if (a.status.eval_actor && core::SecondsSince(a.last) < 3.0 && a.status.state != kActorStopped &&
              !evals_logged_.count({id, state_.policy_version}))
            return false;
        return true;
      },
      600, fmt::format("the evaluation of weights version {}", state_.policy_version));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the last acks reach the actors
  return Status::Ok();
}

}  // namespace

Status RunLearner(const TrainConfig& config, const LearnerOptions& options) {
  Learner learner(config, options);
  return learner.Run();
}

}  // namespace law::learner
