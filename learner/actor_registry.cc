#include "learner/actor_registry.h"

#include "common/wire/protocol.h"

namespace law::learner {

namespace {

double Seconds(TimePoint from, TimePoint to) { return std::chrono::duration<double>(to - from).count(); }

bool Stopped(const law_wire_ActorStatus& s) { return s.state == wire::ToWire(wire::ActorState::kStopped); }

}  // namespace

ActorRegistry::Seen ActorRegistry::OnStatus(const law_wire_ActorStatus& s, TimePoint arrival) {
  auto it = actors_.find(s.actor_id);
  if (it == actors_.end()) {
    if (actors_.size() >= max_actors_ && !EvictOne(arrival)) {
      if (!full_logged_)
        log_->warn(
            "{} actors known, every one live: status from actor {} (and any new one) is ignored until one "
            "goes silent",
            actors_.size(), s.actor_id);
      full_logged_ = true;
      return Seen::kIgnored;
    }
    it = actors_.emplace(s.actor_id, Entry{}).first;
  } else if (arrival < it->second.last) {
    return Seen::kKnown;  // older than what was heard already
  }
  Entry& e = it->second;
  const bool fresh = e.last == TimePoint{} || e.status.incarnation != s.incarnation;
  const bool back = e.silent && !fresh;
  e.status = s;
  e.last = arrival;
  e.silent = false;
  if (back) {
    log_->info("actor {} is back", s.actor_id);
    return Seen::kBack;
  }
  if (fresh && !s.eval_actor) {
    log_->info("actor {} joined (incarnation {:016x})", s.actor_id, s.incarnation);
    return Seen::kJoined;
  }
  return Seen::kKnown;
}

std::vector<uint32_t> ActorRegistry::Sweep(TimePoint now) {
  std::vector<uint32_t> out;
  for (auto& [id, e] : actors_)
    if (!e.silent && !Stopped(e.status) && Seconds(e.last, now) > wire::kLivenessSeconds) {
      e.silent = true;
      out.push_back(id);
      log_->warn(
          "actor {} silent for {:.0f} s (stuck, cut off or gone; last state {}, {} unacked): not waited for until it "
          "is back",
          id, wire::kLivenessSeconds, e.status.state, e.status.outbox);
    }
  return out;
}

bool ActorRegistry::EvictOne(TimePoint now) {
  auto oldest = actors_.end();
  for (auto it = actors_.begin(); it != actors_.end(); ++it)
    if (!IsLive(it->second, now) && (oldest == actors_.end() || it->second.last < oldest->second.last)) oldest = it;
  if (oldest == actors_.end()) return false;
  if (!evict_logged_)
    log_->warn(
        "{} actors known: actor {} (not heard for {:.0f} s) makes room for a new one; further evictions are "
        "counted, not logged",
        actors_.size(), oldest->first, Seconds(oldest->second.last, now));
  evict_logged_ = true;
  evaluated_.erase(oldest->first);
  actors_.erase(oldest);
  ++evicted_;
  return true;
}

void ActorRegistry::OnEvaluation(uint32_t actor, uint64_t version) {
  EvaluatedVersions& e = evaluated_[actor];
  e.versions.insert(version);
  while (e.versions.size() > kEvaluatedKept) {
    e.below = *e.versions.begin() + 1;
    e.versions.erase(e.versions.begin());
  }
}

bool ActorRegistry::Evaluated(uint32_t actor, uint64_t version) const {
  auto it = evaluated_.find(actor);
  return it != evaluated_.end() && (version < it->second.below || it->second.versions.count(version) > 0);
}

bool ActorRegistry::IsLive(const Entry& e, TimePoint now) const {
  return Seconds(e.last, now) < wire::kLivenessSeconds && !Stopped(e.status);
}

std::vector<uint32_t> ActorRegistry::Live(TimePoint now) const {
  std::vector<uint32_t> out;
  for (const auto& [id, e] : actors_)
    if (!e.status.eval_actor && IsLive(e, now)) out.push_back(id);
  return out;
}

std::vector<uint32_t> ActorRegistry::NotDrained(uint32_t iteration, TimePoint now) const {
  std::vector<uint32_t> out;
  for (uint32_t id : Live(now)) {
    const auto& s = actors_.at(id).status;
    if (s.state != wire::ToWire(wire::ActorState::kPaused) || s.outbox != 0 || s.iteration != iteration)
      out.push_back(id);
  }
  return out;
}

bool ActorRegistry::Drained(uint32_t iteration, TimePoint now) const { return NotDrained(iteration, now).empty(); }

bool ActorRegistry::EvaluationPending(uint64_t version, TimePoint now) const {
  for (const auto& [id, e] : actors_)
    if (e.status.eval_actor && IsLive(e, now) && !Evaluated(id, version)) return true;
  return false;
}

std::string ActorRegistry::Describe(uint32_t id) const {
  auto it = actors_.find(id);
  if (it == actors_.end()) return fmt::format("actor {} (never heard)", id);
  const auto& s = it->second.status;
  const auto state = wire::FromWire<wire::ActorState>(s.state);
  return fmt::format("actor {} ({}, {} unacked)", id, state ? wire::Describe(*state) : "?", s.outbox);
}

std::string ActorRegistry::Describe(const std::vector<uint32_t>& ids) const {
  std::vector<std::string> parts;
  for (uint32_t id : ids) parts.push_back(Describe(id));
  return fmt::format("{}", fmt::join(parts, ", "));
}

void ActorRegistry::Fill(LearnerNumbers* n, TimePoint now) const {
  for (const auto* s : Recent(now, 10))
    n->actors.push_back({s->actor_id, s->steps_per_s, 0, 0, s->outbox, s->policy_version, s->eval_actor, s->refused});
}

std::vector<const law_wire_ActorStatus*> ActorRegistry::Recent(TimePoint now, double max_age) const {
  std::vector<const law_wire_ActorStatus*> out;
  for (const auto& [id, e] : actors_)
    if (Seconds(e.last, now) <= max_age) out.push_back(&e.status);
  return out;
}

}  // namespace law::learner
