#include "actor/learner_link.h"

#include <charconv>
#include <cmath>
#include <filesystem>

#include "actor/collector.h"  // ParseSupervision
#include "common/core/clock.h"
#include "common/core/fileio.h"
#include "common/core/rng.h"
#include "common/core/text.h"
#include "common/wire/contract.h"

namespace law::actor {

using core::Result;
using core::Status;

namespace {

constexpr size_t kMaxCandidates = 8;  // weights versions held until the control announces one

using store::Refusal;
using wire::Refused;

}  // namespace

Result<std::unique_ptr<LearnerLink>> LearnerLink::Open(const ActorOptions& options, bool eval_actor,
                                                       const policy::PolicyConfig& policy,
                                                       std::shared_ptr<spdlog::logger> log) {
  std::unique_ptr<LearnerLink> l(new LearnerLink(options, eval_actor, std::move(log)));
  auto& opt = l->opt_;
  if (opt.run_name.empty()) {
    if (opt.run_dir.empty()) return Status::InvalidArgument("law-actor: give --run NAME or --run-dir DIR");
    opt.run_name = wire::RunNameFrom(std::filesystem::path(opt.run_dir).filename());
  }
  LAW_RETURN_IF_ERROR(wire::CheckRunName(opt.run_name));
  // The weights this actor takes are its own policy's: their size bounds what it takes.
  l->policy_ = policy.ForImport();
  LAW_ASSIGN_OR_RETURN(l->scratch_, policy::Policy::Create(l->policy_, 0));
  l->max_weights_bytes_ = 2 * l->scratch_->ExportWeights().size() + wire::kMaxConfigJsonBytes;
  const std::string process = fmt::format("{}-{}", eval_actor ? "eval" : "actor", opt.actor_id);
  if (!opt.run_dir.empty()) {
    l->binding_file_ = fmt::format("{}/actors/{}.run_id", opt.run_dir, process);
    LAW_RETURN_IF_ERROR(l->LoadBinding());
    const std::string path = fmt::format("{}/metrics/{}.jsonl", opt.run_dir, process);
    LearnerLink* self = l.get();
    LAW_ASSIGN_OR_RETURN(l->metrics_, monitor::MetricsLog::Start(path, [self] {
                           std::lock_guard lock(self->status_mu_);
                           return self->status_json_;
                         }));
  }
  LAW_ASSIGN_OR_RETURN(l->pp_, wire::Participant::Create(opt.domain, opt.run_name));
  LAW_ASSIGN_OR_RETURN(l->control_in_, wire::Reader<law_wire_Control>::Create(*l->pp_));
  LAW_ASSIGN_OR_RETURN(l->weights_in_, wire::Reader<law_wire_Weights>::Create(*l->pp_));
  // In this actor's own partition: the learner refuses samples whose writer's
  // partition does not name the actor they claim to come from, and writes each
  // actor's acks there (with DDS Security, no other actor may read them).
  const std::string mine = wire::ActorPartition(opt.actor_id);
  LAW_ASSIGN_OR_RETURN(l->ack_in_, wire::Reader<law_wire_Ack>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->traj_out_, wire::Writer<law_wire_Trajectory>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->status_out_, wire::Writer<law_wire_ActorStatus>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->eval_out_, wire::Writer<law_wire_EvalResult>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->ws_, wire::WaitSet::Create(*l->pp_));
  LAW_RETURN_IF_ERROR(l->ws_->Attach(*l->control_in_));
  LAW_RETURN_IF_ERROR(l->ws_->Attach(*l->weights_in_));
  LAW_RETURN_IF_ERROR(l->ws_->Attach(*l->ack_in_));
  return l;
}

Status LearnerLink::LoadBinding() {
  if (!std::filesystem::exists(binding_file_)) return Status::Ok();
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(binding_file_));
  std::string_view t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.remove_suffix(1);
  uint64_t id = 0;
  auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), id, 16);
  if (t.size() != 16 || ec != std::errc() || end != t.data() + t.size() || id == 0)
    return Status::Corruption("{}: '{}' is not a run id (16 hex digits); remove the file to serve any run",
                              binding_file_, core::Printable(t, 40));
  run_id_ = id;
  log_->info("serving run {:016x} (as {} says)", run_id_, binding_file_);
  return Status::Ok();
}

void LearnerLink::OnControl(const law_wire_Control& s) {
  if (auto r = wire::CheckControl(s, run_id_)) return refusals_.Refuse(std::nullopt, *r, "a run control");
  Control c;
  c.supervision = s.supervision ? s.supervision : "";
  if (auto sup = ParseSupervision(c.supervision); !sup.ok())
    return refusals_.Refuse(std::nullopt, Refused{Refusal::kSupervision, sup.status().message()}, "a run control");
  c.run_id = s.run_id;
  c.incarnation = s.learner_incarnation;
  c.iteration = static_cast<int>(s.iteration);
  c.iterations = static_cast<int>(s.iterations);
  c.beta = s.beta;
  c.policy_version = s.policy_version;
  c.policy_crc = s.policy_crc;
  c.phase = *wire::FromWire<wire::Command>(s.phase);
  c.async = s.async_mode;
  // One learner's control only moves on: an earlier iteration or phase, or
  // older weights, from the incarnation it follows is a replay.
  if (control_ && control_->incarnation == c.incarnation &&
      (std::make_pair(c.iteration, wire::ToWire(c.phase)) <
           std::make_pair(control_->iteration, wire::ToWire(control_->phase)) ||
       c.policy_version < control_->policy_version))
    return refusals_.Refuse(
        std::nullopt,
        Refused{Refusal::kVersion,
                fmt::format("a run control of iteration {} ({}, weights {}) after the learner's iteration {} ({}, "
                            "weights {}): a replay",
                            c.iteration, wire::Name(c.phase), c.policy_version, control_->iteration,
                            wire::Name(control_->phase), control_->policy_version)},
        "a run control");
  if (run_id_ == 0) {
    run_id_ = c.run_id;
    if (!binding_file_.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(std::filesystem::path(binding_file_).parent_path(), ec);
      if (auto st = core::WriteFileAtomic(binding_file_, fmt::format("{:016x}\n", run_id_)); !st.ok())
        log_->warn("the run served is not kept ({}): a restarted actor takes the first run control it sees",
                   st.ToString());
    }
    log_->info("serving run {:016x}{}", run_id_, binding_file_.empty() ? "" : " (kept in " + binding_file_ + ")");
  }
  if (!control_ || control_->incarnation != c.incarnation)
    log_->info("learner {:016x} of run {:016x}{}: iteration {}, phase {}", c.incarnation, c.run_id,
               control_ ? " (the run's learner resumed)" : "", c.iteration, wire::Name(c.phase));
  control_ = std::move(c);
}

void LearnerLink::OnWeights(const law_wire_Weights& s) {
  if (auto r = wire::CheckWeights(s, {run_id_, max_weights_bytes_}))
    return refusals_.Refuse(std::nullopt, *r, "weights");
  const WeightsKey key{s.version, s.state_crc};
  if (taken_ && (key == *taken_ || key.first < taken_->first)) return;  // decided on already, or older
  Weights x;
  x.run_id = s.run_id;
  x.version = s.version;
  x.crc = s.state_crc;
  x.state.assign(wire::View(s.state));
  candidates_[key] = std::move(x);
  if (candidates_.size() > kMaxCandidates) candidates_.erase(std::prev(candidates_.end()));  // the farthest ahead
}

void LearnerLink::TakeAnnounced() {
  if (!control_) return;
  const WeightsKey announced{control_->policy_version, control_->policy_crc};
  for (auto it = candidates_.begin(); it != candidates_.end();) {
    const WeightsKey key = it->first;
    if (key.first > announced.first) break;  // not announced yet
    Weights w = std::move(it->second);
    it = candidates_.erase(it);
    if (w.run_id != control_->run_id || key.first < announced.first || key == taken_) continue;  // superseded
    if (key != announced) {
      refusals_.Refuse(std::nullopt,
                       Refused{Refusal::kVersion, fmt::format("weights {} of CRC {:08x}: the learner announced CRC "
                                                              "{:08x} for that version (a replay or a forgery)",
                                                              key.first, key.second, announced.second)},
                       "weights");
      continue;
    }
    taken_ = key;
    if (auto st = CheckOwnPolicy(key, w.state); !st.ok()) {
      refusals_.Refuse(std::nullopt, Refused{Refusal::kWeights, fmt::format("weights {}: {}", key.first, st.message())},
                       "weights");
      continue;
    }
    pending_ = std::move(w);
  }
}

Status LearnerLink::CheckOwnPolicy(const WeightsKey& key, const std::string& state) {
  // Into the scratch policy made once (building a policy per version took
  // ~40 ms of every weights update: docs/BENCHMARKS.md); what it held before
  // does not matter, an import replaces every parameter or fails.
  scratch_holds_.reset();
  LAW_RETURN_IF_ERROR(scratch_->ImportWeights(state));
  LAW_RETURN_IF_ERROR(scratch_->CheckFinite());
  scratch_holds_ = key;
  return Status::Ok();
}

Result<bool> LearnerLink::CopyCheckedWeights(const Weights& w, policy::ActingPolicy* dst) {
  if (scratch_holds_ != WeightsKey{w.version, w.crc}) return false;  // a later version was imported since
  LAW_RETURN_IF_ERROR(dst->CopyWeightsFrom(*scratch_));
  return true;
}

void LearnerLink::OnAck(const law_wire_Ack& s, Outbox* outbox) {
  if (s.actor_id != opt_.actor_id) return;  // another actor's (every actor reads the keyed topic)
  const uint64_t written = written_below_.load();
  const uint64_t sent_below = written > 0 ? std::max(written, start_below_) : 0;
  if (auto r = wire::CheckAck(s, {run_id_, sent_below})) return refusals_.Refuse(std::nullopt, *r, "an ack");
  ack_.incarnation = s.learner_incarnation;
  ack_.durable = store::DurableSeqs::From(s.watermark, s.above._buffer, s.above._length);
  if (written == 0)  // where a starting actor stands: every seq it may be told of is below
    start_below_ = std::max(start_below_, ack_.durable.above.empty() ? s.watermark : *ack_.durable.above.rbegin() + 1);
  if (outbox) outbox->OnAck(ack_.durable);
}

Status LearnerLink::Poll(Outbox* outbox) {
  // Each sample is a boundary: one that makes a check throw is refused, not fatal.
  auto guarded = [&](const char* what, auto&& fn) {
    try {
      fn();
    } catch (const std::exception& e) {
      refusals_.Refuse(std::nullopt, Refused{Refusal::kInternal, e.what()}, what);
    }
  };
  // Samples in an encoding the actor does not deserialise (wire::CheckDeserialisable).
  auto malformed = [&](const char* what) {
    return [this, what](const wire::SampleInfo&, const std::string& why) {
      refusals_.Refuse(std::nullopt, Refused{Refusal::kMalformed, why}, what);
    };
  };
  auto c = control_in_->Take([&](const law_wire_Control& s) { guarded("a run control", [&] { OnControl(s); }); }, 32,
                             malformed("a run control"));
  auto w = weights_in_->Take([&](const law_wire_Weights& s) { guarded("weights", [&] { OnWeights(s); }); }, 32,
                             malformed("weights"));
  auto a = ack_in_->Take([&](const law_wire_Ack& s) { guarded("an ack", [&] { OnAck(s, outbox); }); }, 32,
                         malformed("an ack"));
  guarded("weights", [&] { TakeAnnounced(); });
  for (auto* r : {&c, &w, &a})
    if (!r->ok()) return r->status();
  return Status::Ok();
}

std::optional<Weights> LearnerLink::TakePendingWeights() {
  std::optional<Weights> w = std::move(pending_);
  pending_.reset();
  return w;
}

Status LearnerLink::WriteTrajectory(uint64_t run_id, uint64_t seq, const Outbox::Entry& e) const {
  // Before the write: the learner may ack the seq as soon as it is on the wire.
  for (uint64_t w = written_below_.load(); w < seq + 1 && !written_below_.compare_exchange_weak(w, seq + 1);) {
  }
  law_wire_Trajectory t{};
  t.actor_id = opt_.actor_id;
  t.run_id = run_id;
  t.seq = seq;
  t.policy_version = e.policy_version;
  t.iteration = e.iteration;
  t.record = wire::BorrowBytes(e.bytes);
  return traj_out_->Write(t);
}

Outbox::SendFn LearnerLink::Writer() {
  return [this](uint64_t seq, const Outbox::Entry& e) { return WriteTrajectory(control_->run_id, seq, e); };
}

Status LearnerLink::Resend(Outbox& outbox, double resend_seconds) {
  // Sends again what the learner has not acked: after resend_seconds, or at
  // once to a learner that has restarted since.
  if (!control_ || !LearnerMatched()) return Status::Ok();
  return outbox.Resend(control_->incarnation, resend_seconds, core::SteadyClock::now(), Writer());
}

void LearnerLink::Report(const ActorReport& r, const Outbox* outbox) {
  const double rss = monitor::ResidentMemoryMb();
  law_wire_ActorStatus s{};
  s.actor_id = opt_.actor_id;
  s.wire_version = wire::kWireVersion;
  s.incarnation = incarnation_;
  s.run_id = control_ ? control_->run_id : 0;
  s.eval_actor = eval_actor_;
  s.state = wire::ToWire(r.state);
  s.iteration = r.iteration;
  s.policy_version = r.policy_version;
  s.steps_per_s = r.steps_per_s;
  s.steps = r.steps;
  s.episodes = r.episodes;
  s.outbox = outbox ? static_cast<uint32_t>(outbox->size()) : 0;
  s.outbox_bytes = outbox ? outbox->bytes() : 0;
  s.share_render = r.share_render;
  s.share_label = r.share_label;
  s.share_inference = r.share_inference;
  s.share_waiting = r.share_waiting;
  s.rss_mb = std::isfinite(rss) ? rss : 0;  // peers refuse a status with a number that is not finite
  s.refused = refusals_.total();
  (void)status_out_->Write(s);
  nlohmann::json by_kind = nlohmann::json::object();
  for (size_t k = 0; k < store::kNumRefusals; ++k)
    if (refusals_.counts()[k] > 0) by_kind[store::Name(static_cast<Refusal>(k))] = refusals_.counts()[k];
  nlohmann::json j = {{"process", fmt::format("{}-{}", eval_actor_ ? "eval" : "actor", opt_.actor_id)},
                      {"actor_id", opt_.actor_id},
                      {"state", wire::Describe(r.state)},
                      {"iteration", s.iteration},
                      {"policy_version", s.policy_version},
                      {"weights_crc", fmt::format("{:08x}", r.weights_crc)},
                      {"steps_per_s", s.steps_per_s},
                      {"episodes", s.episodes},
                      {"outbox", s.outbox},
                      {"outbox_bytes", s.outbox_bytes},
                      {"share_render", s.share_render},
                      {"share_label", s.share_label},
                      {"share_record", r.share_record},  // the metrics line's only (not in the status sample)
                      {"share_inference", s.share_inference},
                      {"share_waiting", s.share_waiting},
                      {"refused", s.refused},
                      {"refused_by_kind", std::move(by_kind)}};
  std::lock_guard lock(status_mu_);
  status_json_ = std::move(j);
}

Status LearnerLink::PublishEval(const EvalReport& r) {
  law_wire_EvalResult e{};
  e.actor_id = opt_.actor_id;
  e.policy_version = r.policy_version;
  e.run_id = r.run_id;
  e.iteration = static_cast<uint32_t>(r.policy_version);
  e.split = wire::BorrowString(r.split);
  const metrics::MetricMeans& m = r.means;
  e.episodes = static_cast<uint32_t>(m.episodes);
  e.tl = m.tl;
  e.ne = m.ne;
  e.os = m.os;
  e.sr = m.success;
  e.spl = m.spl;
  e.ndtw = m.ndtw;
  e.sdtw = m.sdtw;
  e.wa = m.wa;
  return eval_out_->Write(e);
}

double LearnerLink::Wait(double seconds) {
  const auto t0 = core::SteadyClock::now();
  ws_->Wait(seconds);
  return core::SecondsSince(t0);
}

}  // namespace law::actor
