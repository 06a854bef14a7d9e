#include "actor/learner_link.h"

#include <cmath>
#include <filesystem>

#include "common/core/clock.h"
#include "common/core/fileio.h"
#include "common/core/rng.h"
#include "common/core/text.h"
#include "common/wire/contract.h"

namespace law::actor {

using core::Result;
using core::Status;

Result<std::unique_ptr<LearnerLink>> LearnerLink::Open(const ActorOptions& options, bool eval_actor,
                                                       std::shared_ptr<spdlog::logger> log) {
  std::unique_ptr<LearnerLink> l(new LearnerLink(options, eval_actor, std::move(log)));
  auto& opt = l->opt_;
  if (opt.run_name.empty()) {
    if (opt.run_dir.empty()) return Status::InvalidArgument("law-actor: give --run NAME or --run-dir DIR");
    opt.run_name = wire::RunNameFrom(std::filesystem::path(opt.run_dir).filename());
  }
  LAW_RETURN_IF_ERROR(wire::CheckRunName(opt.run_name));
  if (!opt.run_dir.empty()) {
    const std::string path =
        fmt::format("{}/metrics/{}-{}.jsonl", opt.run_dir, eval_actor ? "eval" : "actor", opt.actor_id);
    LearnerLink* self = l.get();
    LAW_ASSIGN_OR_RETURN(l->metrics_, monitor::MetricsLog::Start(path, [self] {
                           std::lock_guard lock(self->status_mu_);
                           return self->status_json_;
                         }));
  }
  LAW_ASSIGN_OR_RETURN(l->pp_, wire::Participant::Create(opt.domain, opt.run_name));
  LAW_ASSIGN_OR_RETURN(l->control_in_, wire::Reader<law_wire_Control>::Create(*l->pp_));
  LAW_ASSIGN_OR_RETURN(l->weights_in_, wire::Reader<law_wire_Weights>::Create(*l->pp_));
  LAW_ASSIGN_OR_RETURN(l->ack_in_, wire::Reader<law_wire_Ack>::Create(*l->pp_));
  // In this actor's own partition: the learner refuses samples whose writer's
  // partition does not name the actor they claim to come from.
  const std::string mine = wire::ActorPartition(opt.actor_id);
  LAW_ASSIGN_OR_RETURN(l->traj_out_, wire::Writer<law_wire_Trajectory>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->status_out_, wire::Writer<law_wire_ActorStatus>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->eval_out_, wire::Writer<law_wire_EvalResult>::Create(*l->pp_, mine));
  LAW_ASSIGN_OR_RETURN(l->ws_, wire::WaitSet::Create(*l->pp_));
  LAW_RETURN_IF_ERROR(l->ws_->Attach(*l->control_in_));
  LAW_RETURN_IF_ERROR(l->ws_->Attach(*l->weights_in_));
  LAW_RETURN_IF_ERROR(l->ws_->Attach(*l->ack_in_));
  return l;
}

void LearnerLink::Refuse(const char* what, const std::string& why) {
  if (refused_logged_.size() < 64 && refused_logged_.insert(std::string(what) + ":" + why.substr(0, 24)).second)
    log_->warn("ignoring {} from the learner: {} (logged once per kind)", what, core::Printable(why, 300));
}

Status LearnerLink::Poll(Outbox* outbox) {
  auto c = control_in_->Take([&](const law_wire_Control& s) {
    if (auto refused = wire::CheckControl(s)) return Refuse("run control", refused->message);
    Control c;
    c.run_id = s.run_id;
    c.incarnation = s.learner_incarnation;
    c.iteration = static_cast<int>(s.iteration);
    c.iterations = static_cast<int>(s.iterations);
    c.beta = s.beta;
    c.supervision = s.supervision ? s.supervision : "";
    c.policy_version = s.policy_version;
    c.phase = *wire::FromWire<wire::Command>(s.phase);
    c.async = s.async_mode;
    if (!control_ || control_->incarnation != c.incarnation)
      log_->info("learner {:016x} of run {:016x}: iteration {}, phase {}", c.incarnation, c.run_id, c.iteration,
                 wire::Name(c.phase));
    control_ = std::move(c);
  });
  auto w = weights_in_->Take([&](const law_wire_Weights& s) {
    if (control_ && s.run_id != control_->run_id) return;
    Weights x;
    x.version = s.version;
    x.crc = s.state_crc;
    x.config_json = s.policy_config_json ? s.policy_config_json : "";
    x.state.assign(wire::View(s.state));
    if (core::Crc32(x.state) != x.crc)
      return Refuse("weights", fmt::format("version {}: CRC {:08x} does not match the sample's {:08x}", x.version,
                                           core::Crc32(x.state), x.crc));
    if (applied_ != x.version) pending_ = std::move(x);
  });
  auto a = ack_in_->Take([&](const law_wire_Ack& s) {
    if (s.actor_id != opt_.actor_id || (control_ && s.run_id != control_->run_id)) return;
    ack_.incarnation = s.learner_incarnation;
    ack_.durable = store::DurableSeqs::From(s.watermark, s.above._buffer, s.above._length);
    if (outbox) outbox->OnAck(ack_.durable);
  });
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
  (void)status_out_->Write(s);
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
                      {"share_waiting", s.share_waiting}};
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
