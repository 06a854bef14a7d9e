#include "common/store/record_contract.h"

#include <fmt/format.h>

#include <cmath>

#include "common/core/text.h"

namespace law::store {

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
    case Refusal::kSupervision:
      return "supervision";
    case Refusal::kWeights:
      return "weights";
    case Refusal::kAck:
      return "ack";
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
bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
}  // namespace

std::optional<Refused> CheckTextField(std::string_view what, std::string_view s, size_t max_bytes) {
  std::string why = core::CheckText(what, s, max_bytes);
  if (why.empty()) return std::nullopt;
  return Refused{Refusal::kText, std::move(why)};
}

std::optional<Refused> CheckNumberField(std::string_view what, double v, double lo, double hi, Refusal kind) {
  if (InRange(v, lo, hi)) return std::nullopt;
  return Refused{kind, fmt::format("{} {} is not in [{}, {}]", what, v, lo, hi)};
}

Refusal FromRecordFault(RecordFault f) {
  switch (f) {
    case RecordFault::kImage:
      return Refusal::kImage;
    case RecordFault::kAction:
      return Refusal::kAction;
    case RecordFault::kNumber:
      return Refusal::kNumber;
    case RecordFault::kSchema:
      return Refusal::kSchema;
    case RecordFault::kNone:
    case RecordFault::kNotARecord:
      break;
  }
  return Refusal::kMalformed;
}

std::optional<Refused> CheckRecord(const TrajectorySummary& s, const RecordContract& c) {
  const TrajectoryRecord& r = s.header;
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
  return FirstRefusal(
      [&] { return CheckTextField("episode id", r.episode_id, kMaxIdBytes); },
      [&] { return CheckTextField("scene id", r.scene_id, kMaxIdBytes); },
      [&] { return CheckTextField("oracle", r.oracle, kMaxNameBytes); },
      [&] { return CheckNumberField("beta", r.beta, 0, 1); },
      // Geodesic metres; infinite when the goal is unreachable from where the episode ended.
      [&]() -> std::optional<Refused> {
        if (std::isnan(r.distance_to_goal) || r.distance_to_goal < 0)
          return Refused{Refusal::kNumber, fmt::format("distance to goal {} is not a distance", r.distance_to_goal)};
        return std::nullopt;
      },
      [&] { return CheckNumberField("DAgger iteration", r.dagger_iteration, 0, 1e6); });
}

}  // namespace law::store
