#include "learner/actor_channel.h"

#include <optional>

#include "common/wire/dds.h"
#include "common/wire/topics.h"
#include "learner/publisher.h"

namespace law::learner {
namespace {

class DdsActorChannel : public ActorChannel {
 public:
  explicit DdsActorChannel(Publisher& out) : out_(out) {}

  core::Status Open(wire::Participant& pp) {
    LAW_ASSIGN_OR_RETURN(traj_in_, wire::Reader<law_wire_Trajectory>::Create(pp, wire::kAnyActorPartition));
    LAW_ASSIGN_OR_RETURN(status_in_, wire::Reader<law_wire_ActorStatus>::Create(pp, wire::kAnyActorPartition));
    LAW_ASSIGN_OR_RETURN(eval_in_, wire::Reader<law_wire_EvalResult>::Create(pp, wire::kAnyActorPartition));
    LAW_ASSIGN_OR_RETURN(ws_, wire::WaitSet::Create(pp));
    LAW_RETURN_IF_ERROR(ws_->Attach(*traj_in_));
    LAW_RETURN_IF_ERROR(ws_->Attach(*status_in_));
    return ws_->Attach(*eval_in_);
  }

  core::Result<int> TakeTrajectories(const TrajectoryFn& fn) override {
    // In place (dds_takecdr): the records are validated and stored from DDS's
    // receive buffers, without a deserialised copy.
    return wire::TakeTrajectories(
        *traj_in_, [&](const std::vector<wire::TrajectoryView>& b, const std::vector<dds_instance_handle_t>& w,
                       const std::vector<std::string>& errors) {
          std::vector<std::optional<uint32_t>> who;
          who.reserve(w.size());
          for (auto h : w) who.push_back(writers_.ActorOf(*traj_in_, h));
          fn(b, who, errors);
        });
  }
  core::Result<int> TakeStatus(const StatusFn& fn, const UnparsedFn& unparsed) override {
    return status_in_->Take(
        [&](const law_wire_ActorStatus& a, const wire::SampleInfo& info) {
          fn(a, {info.Arrival(), writers_.Speaks(*status_in_, info.writer, a.actor_id)});
        },
        32, [&](const wire::SampleInfo&, const std::string& why) { unparsed(why); });
  }
  core::Result<int> TakeEvals(const EvalFn& fn, const UnparsedFn& unparsed) override {
    return eval_in_->Take(
        [&](const law_wire_EvalResult& r, const wire::SampleInfo& info) {
          fn(r, {info.Arrival(), writers_.Speaks(*eval_in_, info.writer, r.actor_id)});
        },
        32, [&](const wire::SampleInfo&, const std::string& why) { unparsed(why); });
  }
  void Wait(double seconds) override { ws_->Wait(seconds); }
  void Wake() override { ws_->Wake(); }
  void Ack(uint32_t actor, const store::DurableSeqs& durable) override { out_.Ack(actor, durable); }
  core::Status Control(wire::Command phase, int iteration, uint64_t policy_version) override {
    return out_.Control(phase, iteration, policy_version);
  }

 private:
  Publisher& out_;
  std::optional<wire::Reader<law_wire_Trajectory>> traj_in_;
  std::optional<wire::Reader<law_wire_ActorStatus>> status_in_;
  std::optional<wire::Reader<law_wire_EvalResult>> eval_in_;
  std::optional<wire::WaitSet> ws_;
  wire::WriterIdentities writers_;
};

}  // namespace

core::Result<std::unique_ptr<ActorChannel>> OpenActorChannel(wire::Participant& pp, Publisher& out) {
  auto c = std::make_unique<DdsActorChannel>(out);
  LAW_RETURN_IF_ERROR(c->Open(pp));
  return std::unique_ptr<ActorChannel>(std::move(c));
}

}  // namespace law::learner
