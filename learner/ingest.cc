#include "learner/ingest.h"

#include <cmath>

#include "common/core/text.h"
#include "common/wire/protocol.h"

namespace law::learner {

const char* Name(Refusal r) {
  switch (r) {
    case Refusal::kMalformed:
      return "malformed";
    case Refusal::kSchema:
      return "schema";
    case Refusal::kWireVersion:
      return "wire_version";
    case Refusal::kIdentity:
      return "identity";
    case Refusal::kRun:
      return "run";
    case Refusal::kOversized:
      return "oversized";
    case Refusal::kSeq:
      return "seq";
    case Refusal::kHeader:
      return "header";
    case Refusal::kEpisode:
      return "episode";
    case Refusal::kSensors:
      return "sensors";
    case Refusal::kVersion:
      return "version";
    case Refusal::kSteps:
      return "steps";
    case Refusal::kTokens:
      return "tokens";
    case Refusal::kProgress:
      return "progress";
    case Refusal::kAction:
      return "action";
    case Refusal::kImage:
      return "image";
    case Refusal::kText:
      return "text";
    case Refusal::kNumber:
      return "number";
    case Refusal::kMetrics:
      return "metrics";
    case Refusal::kInternal:
      return "internal";
  }
  return "?";
}

namespace {

using core::CheckText;
using core::Printable;

std::optional<Refused> Text(std::string_view what, std::string_view s, size_t max_bytes) {
  std::string why = CheckText(what, s, max_bytes);
  if (why.empty()) return std::nullopt;
  return Refused{Refusal::kText, std::move(why)};
}

bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

std::optional<Refused> Number(std::string_view what, double v, double lo, double hi, Refusal kind = Refusal::kNumber) {
  if (InRange(v, lo, hi)) return std::nullopt;
  return Refused{kind, fmt::format("{} {} is not in [{}, {}]", what, v, lo, hi)};
}

std::optional<Refused> WireVersion(const char* what, uint32_t v) {
  if (v == wire::kWireVersion) return std::nullopt;
  return Refused{Refusal::kWireVersion,
                 fmt::format("{} of wire version {}, this build speaks {}", what, v, wire::kWireVersion)};
}

// Returns the first refusal of a list of checks.
template <class... C>
std::optional<Refused> First(C&&... checks) {
  std::optional<Refused> out;
  ((out ? void() : void(out = checks())), ...);
  return out;
}

}  // namespace

Refusal FromRecordFault(store::RecordFault f) {
  switch (f) {
    case store::RecordFault::kImage:
      return Refusal::kImage;
    case store::RecordFault::kAction:
      return Refusal::kAction;
    case store::RecordFault::kNumber:
      return Refusal::kNumber;
    case store::RecordFault::kSchema:
      return Refusal::kSchema;
    case store::RecordFault::kNone:
    case store::RecordFault::kNotARecord:
      break;
  }
  return Refusal::kMalformed;
}

std::optional<Refused> CheckRecord(const store::TrajectorySummary& s, const RecordContract& c) {
  const store::TrajectoryRecord& r = s.header;
  if (s.steps < 1 || s.steps > static_cast<size_t>(c.max_steps) + 1)
    return Refused{Refusal::kSteps,
                   fmt::format("{} steps, a record holds 1 to collect.max_steps + 1 = {}", s.steps, c.max_steps + 1)};
  if (r.instruction_tokens.size() > kMaxTokens)
    return Refused{Refusal::kTokens,
                   fmt::format("{} instruction tokens, more than {}", r.instruction_tokens.size(), kMaxTokens)};
  for (size_t i = 0; i < r.instruction_tokens.size(); ++i)
    if (const int t = r.instruction_tokens[i]; t < 0 || t >= c.vocab_size)
      return Refused{Refusal::kTokens,
                     fmt::format("token {} at position {} is outside the vocabulary [0, {})", t, i, c.vocab_size)};
  if (!InRange(s.progress_min, 0, 1) || !InRange(s.progress_max, 0, 1))
    return Refused{Refusal::kProgress,
                   fmt::format("progress targets from {} to {}, not within [0, 1]", s.progress_min, s.progress_max)};
  if (r.depth_size != c.depth_size || r.rgb_size != c.rgb_size)
    return Refused{Refusal::kSensors, fmt::format("depth {} rgb {}, the policy takes depth {} rgb {}", r.depth_size,
                                                  r.rgb_size, c.depth_size, c.rgb_size)};
  return First(
      [&] { return Text("episode id", r.episode_id, kMaxIdBytes); },
      [&] { return Text("scene id", r.scene_id, kMaxIdBytes); },
      [&] { return Text("oracle", r.oracle, kMaxNameBytes); }, [&] { return Number("beta", r.beta, 0, 1); },
      // Geodesic metres; infinite when the goal is unreachable from where the episode ended.
      [&]() -> std::optional<Refused> {
        if (std::isnan(r.distance_to_goal) || r.distance_to_goal < 0)
          return Refused{Refusal::kNumber, fmt::format("distance to goal {} is not a distance", r.distance_to_goal)};
        return std::nullopt;
      },
      [&] { return Number("DAgger iteration", r.dagger_iteration, 0, 1e6); });
}

std::optional<Refused> CheckSender(const wire::TrajectoryView& s, std::optional<uint32_t> writer_actor,
                                   uint64_t run_id) {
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

Verdict CheckTrajectory(const wire::TrajectoryView& s, const TrajectoryContext& c) {
  const std::string_view bytes = s.record;
  if (bytes.size() > c.max_record_bytes)
    return Refused{Refusal::kOversized,
                   fmt::format("{} bytes, service.max_record_bytes is {}", bytes.size(), c.max_record_bytes)};
  if (s.seq >= c.watermark + kMaxSeqAhead)
    return Refused{Refusal::kSeq, fmt::format("seq {} is {} or more above the actor's watermark {}", s.seq,
                                              kMaxSeqAhead, c.watermark)};
  store::RecordFault fault = store::RecordFault::kNone;
  auto checked = store::ValidateTrajectory(bytes, fmt::format("actor {} seq {}", s.actor_id, s.seq), &fault);
  if (!checked.ok()) return Refused{FromRecordFault(fault), checked.status().ToString()};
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
  if (auto r = CheckRecord(*checked, c.record)) return *r;
  if (rec.policy_version > c.learner_version)
    return Refused{Refusal::kVersion, fmt::format("policy version {}, newer than the learner's {}", rec.policy_version,
                                                  c.learner_version)};
  return Accepted{checked->steps, rec.policy_version, rec.success};
}

Verdict CheckTrajectorySample(const wire::TrajectoryView& s, std::optional<uint32_t> writer_actor,
                              const TrajectoryContext& c) {
  if (auto r = CheckSender(s, writer_actor, c.run_id)) return *r;
  return CheckTrajectory(s, c);
}

std::optional<Refused> CheckActorStatus(const law_wire_ActorStatus& s, uint64_t run_id) {
  return First([&] { return WireVersion("actor status", s.wire_version); },
               [&]() -> std::optional<Refused> {
                 if (run_id != 0 && s.run_id != run_id && s.run_id != 0)  // 0: the actor has no run control yet
                   return Refused{Refusal::kRun, fmt::format("run id {:016x}, this run is {:016x}", s.run_id, run_id)};
                 return std::nullopt;
               },
               [&]() -> std::optional<Refused> {
                 if (wire::FromWire<wire::ActorState>(s.state)) return std::nullopt;
                 return Refused{Refusal::kNumber, fmt::format("actor state {} is not one of the 7", s.state)};
               },
               [&] { return Number("steps/s", s.steps_per_s, 0, 1e9); },
               [&] { return Number("render share", s.share_render, 0, 1); },
               [&] { return Number("label share", s.share_label, 0, 1); },
               [&] { return Number("inference share", s.share_inference, 0, 1); },
               [&] { return Number("waiting share", s.share_waiting, 0, 1); },
               [&] { return Number("RSS MB", s.rss_mb, 0, 1e9); });
}

std::optional<Refused> CheckLearnerStatus(const law_wire_LearnerStatus& s) {
  return First(
      [&] { return WireVersion("learner status", s.wire_version); },
      [&]() -> std::optional<Refused> {
        if (wire::FromWire<wire::LearnerPhase>(s.phase)) return std::nullopt;
        return Refused{Refusal::kNumber, fmt::format("learner phase {} is not one of the 4", s.phase)};
      },
      [&] { return Number("beta", s.beta, 0, 1); },
      [&] { return Number("ingest trajectories/s", s.ingest_trajectories_per_s, 0, 1e9); },
      [&] { return Number("ingest steps/s", s.ingest_steps_per_s, 0, 1e12); },
      [&] { return Number("ingest MB/s", s.ingest_mb_per_s, 0, 1e9); },
      [&] { return Number("train samples/s", s.train_samples_per_s, 0, 1e12); },
      [&] { return Number("loss", s.loss, 0, 1e9); }, [&] { return Number("lag min", s.lag_min, -1e12, 1e12); },
      [&] { return Number("lag mean", s.lag_mean, -1e12, 1e12); },
      [&] { return Number("lag max", s.lag_max, -1e12, 1e12); }, [&] { return Number("RSS MB", s.rss_mb, 0, 1e9); });
}

std::optional<Refused> CheckControl(const law_wire_Control& s) {
  const std::string_view sup = s.supervision ? std::string_view(s.supervision) : std::string_view();
  return First([&] { return WireVersion("run control", s.wire_version); },
               [&]() -> std::optional<Refused> {
                 if (wire::FromWire<wire::Command>(s.phase)) return std::nullopt;
                 return Refused{Refusal::kNumber, fmt::format("control phase {} is not one of the 3", s.phase)};
               },
               [&] { return Number("beta", s.beta, 0, 1); }, [&] { return Text("supervision", sup, kMaxNameBytes); },
               [&] { return Number("iteration", s.iteration, 0, 1e6); },
               [&] { return Number("iterations", s.iterations, 0, 1e6); });
}

std::optional<Refused> CheckEvalResult(const law_wire_EvalResult& s, uint64_t run_id, uint64_t learner_version) {
  const std::string_view split = s.split ? std::string_view(s.split) : std::string_view();
  return First(
      [&]() -> std::optional<Refused> {
        if (s.run_id == run_id) return std::nullopt;
        return Refused{Refusal::kRun, fmt::format("run id {:016x}, this run is {:016x}", s.run_id, run_id)};
      },
      [&] { return Text("split", split, kMaxNameBytes); },
      [&]() -> std::optional<Refused> {
        if (s.policy_version <= learner_version) return std::nullopt;
        return Refused{Refusal::kVersion, fmt::format("an evaluation of weights version {}, newer than the "
                                                      "learner's {}",
                                                      s.policy_version, learner_version)};
      },
      [&] { return Number("episodes", s.episodes, 1, 1e7, Refusal::kMetrics); },
      // Metres: the agent walks at most max_steps x 0.25 m; NE is a geodesic distance.
      [&] { return Number("TL", s.tl, 0, 1e5, Refusal::kMetrics); },
      [&] { return Number("NE", s.ne, 0, 1e5, Refusal::kMetrics); },
      [&] { return Number("OS", s.os, 0, 1, Refusal::kMetrics); },
      [&] { return Number("SR", s.sr, 0, 1, Refusal::kMetrics); },
      [&] { return Number("SPL", s.spl, 0, 1, Refusal::kMetrics); },
      [&] { return Number("nDTW", s.ndtw, 0, 1, Refusal::kMetrics); },
      [&] { return Number("SDTW", s.sdtw, 0, 1, Refusal::kMetrics); },
      [&] { return Number("WA", s.wa, 0, 1, Refusal::kMetrics); });
}

void RefusalLog::Refuse(std::optional<uint32_t> sender, const Refused& r, std::string_view what) {
  ++counts_[static_cast<size_t>(r.kind)];
  const auto key = std::make_pair(sender, r.kind);
  if (logged_.count(key)) return;
  if (logged_.size() >= max_logged_) {
    if (!full_logged_)
      log_->warn("refusals from {} (sender, kind) pairs logged: further new ones are counted, not logged",
                 logged_.size());
    full_logged_ = true;
    return;
  }
  logged_.insert(key);
  log_->warn("refused {} from {} ({}): {} (logged once per sender and kind)", what,
             sender ? fmt::format("actor {}", *sender) : std::string("a sender it does not name"), Name(r.kind),
             Printable(r.message, 400));
}

uint64_t RefusalLog::total() const {
  uint64_t n = 0;
  for (uint64_t c : counts_) n += c;
  return n;
}

}  // namespace law::learner
