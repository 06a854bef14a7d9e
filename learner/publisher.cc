#include "learner/publisher.h"

#include <algorithm>
#include <vector>

#include "common/core/fileio.h"

namespace law::learner {

using core::Result;

Result<std::unique_ptr<Publisher>> Publisher::Create(wire::Participant& pp, uint64_t run_id, uint64_t incarnation,
                                                     const config::TrainConfig& config,
                                                     std::shared_ptr<spdlog::logger> log, size_t max_ack_writers) {
  std::unique_ptr<Publisher> p(
      new Publisher(pp, run_id, incarnation, config, std::move(log), std::max<size_t>(max_ack_writers, 1)));
  LAW_ASSIGN_OR_RETURN(p->weights_, wire::Writer<law_wire_Weights>::Create(pp));
  LAW_ASSIGN_OR_RETURN(p->control_, wire::Writer<law_wire_Control>::Create(pp));
  LAW_ASSIGN_OR_RETURN(p->status_, wire::Writer<law_wire_LearnerStatus>::Create(pp));
  return p;
}

void Publisher::Ack(uint32_t actor, const store::DurableSeqs& l) {
  std::vector<uint64_t> above(l.above.begin(), l.above.end());
  law_wire_Ack a{};
  a.actor_id = actor;
  a.run_id = run_id_;
  a.learner_incarnation = incarnation_;
  a.watermark = l.watermark;
  a.above = {static_cast<uint32_t>(above.size()), static_cast<uint32_t>(above.size()), above.data(), false};
  core::MutexLock lock(ack_mu_);
  auto w = AckWriter(actor);
  core::Status st = w.ok() ? w->Write(a) : w.status();
  if (!st.ok()) log_->warn("ack to actor {}: {}", actor, st.ToString());
}

Result<wire::Writer<law_wire_Ack>> Publisher::AckWriter(uint32_t actor) {
  if (auto it = acks_.find(actor); it != acks_.end()) {
    ack_order_.splice(ack_order_.begin(), ack_order_, it->second.second);
    return it->second.first;
  }
  if (acks_.size() >= max_ack_writers_) {
    const uint32_t oldest = ack_order_.back();
    dds_delete(acks_.at(oldest).first.handle());
    acks_.erase(oldest);
    ack_order_.pop_back();
  }
  LAW_ASSIGN_OR_RETURN(auto w, wire::Writer<law_wire_Ack>::Create(pp_, wire::ActorPartition(actor)));
  ack_order_.push_front(actor);
  acks_.emplace(actor, std::make_pair(w, ack_order_.begin()));
  return w;
}

core::Status Publisher::Weights(const policy::Policy& policy, const store::Checkpoint& state) {
  // The driver keeps non-finite weights from being checkpointed; this is the
  // last check before every actor would act with them.
  LAW_RETURN_IF_ERROR(policy.CheckFinite().WithContext("weights not published"));
  const std::string bytes = policy.ExportWeights();
  const uint32_t crc = core::Crc32(bytes);
  const std::string cfg_json = cfg_.policy.ToJson();
  law_wire_Weights w{};
  w.run_id = run_id_;
  w.version = state.policy_version;
  w.iteration = static_cast<uint32_t>(state.iteration);
  w.policy_config_json = wire::BorrowString(cfg_json);
  w.state_crc = crc;
  w.state = wire::BorrowBytes(bytes);
  // Readers that are behind hold the write back: retry (bounded) rather than lose the version.
  core::Status st;
  for (int i = 0; i < 30; ++i) {
    st = weights_->Write(w);
    if (st.code() != core::StatusCode::kUnavailable) break;
  }
  LAW_RETURN_IF_ERROR(st);
  {
    core::MutexLock lock(crc_mu_);
    published_crc_[state.policy_version] = crc;
    while (published_crc_.size() > 16) published_crc_.erase(published_crc_.begin());
  }
  log_->info("published weights version {} ({} bytes, crc {:08x})", state.policy_version, bytes.size(), crc);
  return core::Status::Ok();
}

core::Status Publisher::Control(wire::Command phase, int iteration, uint64_t policy_version) {
  const std::string sup = schedule_.Supervision(iteration);
  law_wire_Control c{};
  c.wire_version = wire::kWireVersion;
  c.run_id = run_id_;
  c.learner_incarnation = incarnation_;
  c.iteration = static_cast<uint32_t>(iteration);
  c.beta = schedule_.Beta(iteration);
  c.supervision = wire::BorrowString(sup);
  c.policy_version = policy_version;
  c.phase = wire::ToWire(phase);
  c.async_mode = cfg_.mode == config::ServiceMode::kAsync;
  c.iterations = static_cast<uint32_t>(cfg_.iterations);
  {
    core::MutexLock lock(crc_mu_);
    auto it = published_crc_.find(policy_version);
    c.policy_crc = it == published_crc_.end() ? 0 : it->second;
  }
  return control_->Write(c);
}

void Publisher::Status(const LearnerNumbers& n) { (void)status_->Write(ToSample(n, run_id_, incarnation_)); }

}  // namespace law::learner
