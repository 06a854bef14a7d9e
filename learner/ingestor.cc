#include "learner/ingestor.h"

#include <algorithm>

#include "common/core/crash_point.h"

namespace law::learner {

using store::Refusal;
using store::Refused;
using wire::Accepted;
using wire::CheckSender;
using wire::CheckTrajectory;
using wire::TrajectoryContext;
using wire::Verdict;

Ingestor::Ingestor(store::TrajectoryStore& store, const std::vector<store::TrajectoryKey>& keys, uint64_t run_id,
                   const store::Checkpoint& state, TrajectoryContext context, std::shared_ptr<spdlog::logger> log)
    : store_(store),
      context_(std::move(context)),
      log_(log),
      ledger_(Ledger::FromKeys(keys, run_id)),
      refusals_(std::move(log)) {
  context_.run_id = run_id;
  // Each stored record's lag at arrival: the learner's version then is how
  // many versions were published before it.
  lag_.reserve(keys.size());
  success_.reserve(keys.size());
  for (size_t r = 0; r < keys.size(); ++r) {
    const auto version =
        static_cast<int64_t>(std::upper_bound(state.version_records.begin(), state.version_records.end(), r) -
                             state.version_records.begin());
    lag_.push_back(static_cast<int32_t>(version - static_cast<int64_t>(keys[r].policy_version)));
    success_.push_back(keys[r].success);
  }
}

void Ingestor::RefuseUnparsed(const std::string& error, const char* what) {
  refusals_.Refuse(std::nullopt, {Refusal::kMalformed, error}, what);
}

std::set<uint32_t> Ingestor::Ingest(const std::vector<wire::TrajectoryView>& batch,
                                    const std::vector<std::optional<uint32_t>>& writer_actor,
                                    uint64_t learner_version) {
  struct Taken {
    const wire::TrajectoryView* s;
    Accepted a;
  };
  std::vector<Taken> taken;
  std::set<std::pair<uint32_t, uint64_t>> in_batch;
  std::set<uint32_t> ack_to;
  for (size_t i = 0; i < batch.size(); ++i) {
    const wire::TrajectoryView& s = batch[i];
    // Each sample is its own boundary: whatever checking it throws refuses it alone.
    try {
      if (auto r = CheckSender(s, i < writer_actor.size() ? writer_actor[i] : std::nullopt, context_.run_id)) {
        refusals_.Refuse(s.actor_id, *r, "a trajectory");
        continue;
      }
      if (ledger_.Has(s.actor_id, s.seq) || in_batch.count({s.actor_id, s.seq})) {
        ++duplicates_;
        ack_to.insert(s.actor_id);  // the actor missed the ack: tell it again
        continue;
      }
      TrajectoryContext c = context_;
      c.learner_version = learner_version;
      c.watermark = ledger_.Of(s.actor_id).watermark;
      Verdict v = CheckTrajectory(s, c);
      if (auto* r = std::get_if<Refused>(&v)) {
        refusals_.Refuse(s.actor_id, *r, "a trajectory");
        continue;
      }
      in_batch.insert({s.actor_id, s.seq});
      taken.push_back({&s, std::get<Accepted>(v)});
    } catch (const std::exception& e) {
      refusals_.Refuse(s.actor_id, {Refusal::kInternal, fmt::format("checking it threw: {}", e.what())},
                       "a trajectory");
    }
  }
  if (!taken.empty()) {
    std::vector<std::string_view> payloads;
    for (const auto& t : taken) payloads.push_back(t.s->record);
    if (auto st = store_.AppendBatch(payloads); !st.ok()) {
      // Nothing of the batch is acked: the actors keep it and send it again,
      // and the run goes on once the store takes writes (a full disk freed).
      const auto now = core::SteadyClock::now();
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
      return {};
    }
    if (!store_error_.empty()) {
      log_->info("the store takes appends again after {:.0f} s ({} batches refused meanwhile)",
                 core::SecondsSince(store_error_since_), store_refused_batches_);
      store_error_.clear();
    }
    ++interval_.appends;
  }
  for (const auto& t : taken) {
    core::CrashPoint("ingest.appended");
    const auto& s = *t.s;
    ledger_.Add(s.actor_id, s.seq);
    const double lag = static_cast<double>(learner_version) - static_cast<double>(t.a.version);
    lag_.push_back(static_cast<int32_t>(lag));
    success_.push_back(t.a.success);
    interval_.Add(s.actor_id, t.a.steps, s.record.size(), lag);
    ack_to.insert(s.actor_id);
  }
  return ack_to;
}

uint64_t Ingestor::Successes(size_t from, size_t to) const {
  uint64_t n = 0;
  for (size_t r = from; r < std::min(to, success_.size()); ++r) n += success_[r];
  return n;
}

void Ingestor::Fill(LearnerNumbers* n) {
  n->duplicates = duplicates_;
  n->refused = refusals_.counts();
  n->store_error = store_error_;
  n->store_refused_batches = store_refused_batches_;
  n->SetIngest(TakeInterval(), core::SecondsSince(interval_start_));
  interval_start_ = core::SteadyClock::now();
}

IngestInterval Ingestor::TakeInterval() {
  IngestInterval out = std::move(interval_);
  interval_ = {};
  return out;
}

}  // namespace law::learner
