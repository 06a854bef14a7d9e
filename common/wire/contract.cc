#include "common/wire/contract.h"

#include <cmath>

#include "common/core/fileio.h"
#include "common/core/text.h"
#include "common/wire/protocol.h"

namespace law::wire {

using core::Printable;
using store::CheckNumberField;
using store::CheckTextField;
using store::FirstRefusal;
using store::kMaxIdBytes;
using store::kMaxNameBytes;

namespace {

std::optional<Refused> WireVersion(const char* what, uint32_t v) {
  if (v == kWireVersion) return std::nullopt;
  return Refused{Refusal::kWireVersion,
                 fmt::format("{} of wire version {}, this build speaks {}", what, v, kWireVersion)};
}

std::optional<Refused> SameRun(uint64_t sample_run, uint64_t run_id) {
  if (sample_run == 0) return Refused{Refusal::kRun, "run id 0 (no run has it)"};
  if (run_id == 0 || sample_run == run_id) return std::nullopt;
  return Refused{Refusal::kRun, fmt::format("run id {:016x}, this run is {:016x}", sample_run, run_id)};
}

}  // namespace

std::optional<Refused> CheckSender(const TrajectoryView& s, std::optional<uint32_t> writer_actor, uint64_t run_id) {
  if (writer_actor != s.actor_id)
    return Refused{
        Refusal::kIdentity,
        fmt::format("the sample says actor {}, its writer publishes in {} (actor {}'s is 'actor-{}')", s.actor_id,
                    writer_actor ? fmt::format("partition 'actor-{}'", *writer_actor)
                                 : std::string("no single actor's partition"),
                    s.actor_id, s.actor_id)};
  if (s.run_id != run_id)
    return Refused{Refusal::kRun, fmt::format("run id {:016x}, this run is {:016x}", s.run_id, run_id)};
  return std::nullopt;
}

Verdict CheckTrajectory(const TrajectoryView& s, const TrajectoryContext& c) {
  const std::string_view bytes = s.record;
  if (bytes.size() > c.max_record_bytes)
    return Refused{Refusal::kOversized,
                   fmt::format("{} bytes, service.max_record_bytes is {}", bytes.size(), c.max_record_bytes)};
  if (s.seq >= c.watermark + kMaxSeqAhead)
    return Refused{Refusal::kSeq, fmt::format("seq {} is {} or more above the actor's watermark {}", s.seq,
                                              kMaxSeqAhead, c.watermark)};
  store::RecordFault fault = store::RecordFault::kNone;
  auto checked = store::ValidateTrajectory(bytes, fmt::format("actor {} seq {}", s.actor_id, s.seq), &fault);
  if (!checked.ok()) return Refused{store::FromRecordFault(fault), checked.status().ToString()};
  const store::TrajectoryRecord& rec = checked->header;
  if (rec.actor_id != s.actor_id || rec.run_id != s.run_id || rec.seq != s.seq ||
      rec.policy_version != s.policy_version)
    return Refused{Refusal::kHeader,
                   fmt::format("sample says actor {} seq {} version {}, its record actor {} seq {} version {}",
                               s.actor_id, s.seq, s.policy_version, rec.actor_id, rec.seq, rec.policy_version)};
  if (c.episodes) {
    auto ep = c.episodes->find(rec.episode_id);
    if (ep == c.episodes->end() || ep->second != rec.scene_id)
      return Refused{Refusal::kEpisode, fmt::format("episode '{}' in scene '{}' is not in {}",
                                                    Printable(rec.episode_id), Printable(rec.scene_id), c.split)};
  }
  if (auto r = store::CheckRecord(*checked, c.record)) return *r;
  if (rec.policy_version > c.learner_version)
    return Refused{Refusal::kVersion, fmt::format("policy version {}, newer than the learner's {}", rec.policy_version,
                                                  c.learner_version)};
  return Accepted{checked->steps, rec.policy_version, rec.success};
}

Verdict CheckTrajectorySample(const TrajectoryView& s, std::optional<uint32_t> writer_actor,
                              const TrajectoryContext& c) {
  if (auto r = CheckSender(s, writer_actor, c.run_id)) return *r;
  return CheckTrajectory(s, c);
}

std::optional<Refused> CheckActorStatus(const law_wire_ActorStatus& s, uint64_t run_id) {
  return FirstRefusal(
      [&] { return WireVersion("actor status", s.wire_version); },
      [&]() -> std::optional<Refused> {
        if (run_id != 0 && s.run_id != run_id && s.run_id != 0)  // 0: the actor has no run control yet
          return Refused{Refusal::kRun, fmt::format("run id {:016x}, this run is {:016x}", s.run_id, run_id)};
        return std::nullopt;
      },
      [&]() -> std::optional<Refused> {
        if (FromWire<ActorState>(s.state)) return std::nullopt;
        return Refused{Refusal::kNumber, fmt::format("actor state {} is not one of the 7", s.state)};
      },
      [&] { return CheckNumberField("steps/s", s.steps_per_s, 0, 1e9); },
      [&] { return CheckNumberField("render share", s.share_render, 0, 1); },
      [&] { return CheckNumberField("label share", s.share_label, 0, 1); },
      [&] { return CheckNumberField("inference share", s.share_inference, 0, 1); },
      [&] { return CheckNumberField("waiting share", s.share_waiting, 0, 1); },
      [&] { return CheckNumberField("RSS MB", s.rss_mb, 0, 1e9); });
}

std::optional<Refused> CheckLearnerStatus(const law_wire_LearnerStatus& s) {
  return FirstRefusal([&] { return WireVersion("learner status", s.wire_version); },
                      [&]() -> std::optional<Refused> {
                        if (FromWire<LearnerPhase>(s.phase)) return std::nullopt;
                        return Refused{Refusal::kNumber, fmt::format("learner phase {} is not one of the 4", s.phase)};
                      },
                      [&] { return CheckNumberField("beta", s.beta, 0, 1); },
                      [&] { return CheckNumberField("ingest trajectories/s", s.ingest_trajectories_per_s, 0, 1e9); },
                      [&] { return CheckNumberField("ingest steps/s", s.ingest_steps_per_s, 0, 1e12); },
                      [&] { return CheckNumberField("ingest MB/s", s.ingest_mb_per_s, 0, 1e9); },
                      [&] { return CheckNumberField("train samples/s", s.train_samples_per_s, 0, 1e12); },
                      [&] { return CheckNumberField("loss", s.loss, 0, 1e9); },
                      [&] { return CheckNumberField("lag min", s.lag_min, -1e12, 1e12); },
                      [&] { return CheckNumberField("lag mean", s.lag_mean, -1e12, 1e12); },
                      [&] { return CheckNumberField("lag max", s.lag_max, -1e12, 1e12); },
                      [&] { return CheckNumberField("RSS MB", s.rss_mb, 0, 1e9); });
}

std::optional<Refused> CheckControl(const law_wire_Control& s, uint64_t run_id) {
  const std::string_view sup = s.supervision ? std::string_view(s.supervision) : std::string_view();
  return FirstRefusal([&] { return WireVersion("run control", s.wire_version); },
                      [&] { return SameRun(s.run_id, run_id); },
                      [&]() -> std::optional<Refused> {
                        if (FromWire<Command>(s.phase)) return std::nullopt;
                        return Refused{Refusal::kNumber, fmt::format("control phase {} is not one of the 3", s.phase)};
                      },
                      [&] { return CheckNumberField("beta", s.beta, 0, 1); },
                      [&] { return CheckTextField("supervision", sup, kMaxNameBytes); },
                      [&] { return CheckNumberField("iteration", s.iteration, 0, 1e6); },
                      [&] { return CheckNumberField("iterations", s.iterations, 0, 1e6); });
}

std::optional<Refused> CheckWeights(const law_wire_Weights& s, const WeightsContext& c) {
  const std::string_view state(reinterpret_cast<const char*>(s.state._buffer), s.state._length);
  const std::string_view cfg = s.policy_config_json ? std::string_view(s.policy_config_json) : std::string_view();
  return FirstRefusal(
      [&] { return SameRun(s.run_id, c.run_id); },
      [&]() -> std::optional<Refused> {
        if (state.size() <= c.max_bytes) return std::nullopt;
        return Refused{Refusal::kOversized,
                       fmt::format("weights {}: {} bytes, at most {} are taken", s.version, state.size(), c.max_bytes)};
      },
      [&] { return CheckTextField("policy config", cfg, kMaxConfigJsonBytes); },
      [&]() -> std::optional<Refused> {
        const uint32_t crc = core::Crc32(state);
        if (crc == s.state_crc) return std::nullopt;
        return Refused{Refusal::kWeights, fmt::format("weights {}: CRC {:08x} does not match the sample's {:08x}",
                                                      s.version, crc, s.state_crc)};
      });
}

std::optional<Refused> CheckAck(const law_wire_Ack& s, const AckContext& c) {
  if (auto r = SameRun(s.run_id, c.run_id)) return r;
  const uint64_t n = s.above._length;
  if (n > kMaxSeqAhead)
    return Refused{Refusal::kAck, fmt::format("{} seqs above the watermark, at most {} are taken", n, kMaxSeqAhead)};
  const bool started = c.sent_below > 0;
  if (!started && s.watermark >= kMaxStartSeq)
    return Refused{Refusal::kAck, fmt::format("a starting actor told its seqs below {} are held (at most {})",
                                              s.watermark, kMaxStartSeq)};
  const uint64_t hi = started ? c.sent_below : s.watermark + kMaxSeqAhead;
  if (s.watermark > hi)
    return Refused{Refusal::kAck, fmt::format("watermark {}, the actor has sent only seqs below {}", s.watermark, hi)};
  uint64_t prev = s.watermark;
  for (uint64_t i = 0; i < n; ++i) {
    const uint64_t seq = s.above._buffer[i];
    if (seq <= prev)
      return Refused{Refusal::kAck,
                     fmt::format("above[{}] = {} is not above {} (the watermark or the one before)", i, seq, prev)};
    if (seq >= hi)
      return Refused{Refusal::kAck, fmt::format("above[{}] = {}, the actor has sent only seqs below {}", i, seq, hi)};
    prev = seq;
  }
  return std::nullopt;
}

std::optional<Refused> CheckEvalResult(const law_wire_EvalResult& s, uint64_t run_id, uint64_t learner_version) {
  const std::string_view split = s.split ? std::string_view(s.split) : std::string_view();
  return FirstRefusal(
      [&]() -> std::optional<Refused> {
        if (s.run_id == run_id) return std::nullopt;
        return Refused{Refusal::kRun, fmt::format("run id {:016x}, this run is {:016x}", s.run_id, run_id)};
      },
      [&] { return CheckTextField("split", split, kMaxNameBytes); },
      [&]() -> std::optional<Refused> {
        if (s.policy_version <= learner_version) return std::nullopt;
        return Refused{Refusal::kVersion, fmt::format("an evaluation of weights version {}, newer than the "
                                                      "learner's {}",
                                                      s.policy_version, learner_version)};
      },
      [&] { return CheckNumberField("episodes", s.episodes, 1, 1e7, Refusal::kMetrics); },
      // Metres: the agent walks at most max_steps x 0.25 m; NE is a geodesic distance.
      [&] { return CheckNumberField("TL", s.tl, 0, 1e5, Refusal::kMetrics); },
      [&] { return CheckNumberField("NE", s.ne, 0, 1e5, Refusal::kMetrics); },
      [&] { return CheckNumberField("OS", s.os, 0, 1, Refusal::kMetrics); },
      [&] { return CheckNumberField("SR", s.sr, 0, 1, Refusal::kMetrics); },
      [&] { return CheckNumberField("SPL", s.spl, 0, 1, Refusal::kMetrics); },
      [&] { return CheckNumberField("nDTW", s.ndtw, 0, 1, Refusal::kMetrics); },
      [&] { return CheckNumberField("SDTW", s.sdtw, 0, 1, Refusal::kMetrics); },
      [&] { return CheckNumberField("WA", s.wa, 0, 1, Refusal::kMetrics); });
}

void RefusalLog::Refuse(std::optional<uint32_t> sender, const Refused& r, std::string_view what) {
  ++counts_[static_cast<size_t>(r.kind)];
  const auto key = std::make_pair(sender, r.kind);
  if (logged_.count(key)) return;
  if (logged_.size() >= max_logged_ && !order_.empty()) {
    if (!full_logged_)
      log_->warn(
          "refusals from {} (sender, kind) pairs logged: from now on the oldest is forgotten as a new one "
          "comes (and logged again if it recurs)",
          logged_.size());
    full_logged_ = true;
    logged_.erase(order_.front());
    order_.pop_front();
  }
  logged_.insert(key);
  order_.push_back(key);
  log_->warn("refused {} from {} ({}): {} (logged once per sender and kind)", what,
             sender ? fmt::format("actor {}", *sender) : unnamed_, store::Name(r.kind), Printable(r.message, 400));
}

uint64_t RefusalLog::total() const {
  uint64_t n = 0;
  for (uint64_t c : counts_) n += c;
  return n;
}

}  // namespace law::wire
