// `law top`: a live view of a running service from its status topics (the
// learner's and every actor's 1 Hz status), redrawn every second; --once
// prints one view after --wait seconds and exits (scripts and tests).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

#include "common/core/process.h"
#include "common/wire/contract.h"
#include "common/wire/dds.h"
#include "common/wire/protocol.h"
#include "tools/commands.h"

namespace law::tools {
namespace {

using core::Status;
using Clock = std::chrono::steady_clock;

struct TopArgs {
  std::string run;
  int domain = -1;
  bool once = false;
  double wait = 3;
};

// Names of checked samples' enum values (CheckActorStatus / CheckLearnerStatus refused the others).
const char* ActorState(uint8_t s) { return wire::Name(*wire::FromWire<wire::ActorState>(s)); }
const char* LearnerPhase(uint8_t p) { return wire::Name(*wire::FromWire<wire::LearnerPhase>(p)); }

std::string View(const std::string& run, const law_wire_LearnerStatus* l,
                 const std::map<uint32_t, std::pair<law_wire_ActorStatus, Clock::time_point>>& actors,
                 const std::map<std::string, uint64_t>& ignored) {
  std::string out = fmt::format("run {}\n", run);
  if (!ignored.empty()) {
    std::vector<std::string> kinds;
    for (const auto& [k, n] : ignored) kinds.push_back(fmt::format("{} {}", n, k));
    out += fmt::format("ignored status samples that break the contract: {}\n", fmt::join(kinds, ", "));
  }
  if (!l) {
    out += "learner: not seen\n";
  } else {
    out += fmt::format(
        "learner: iteration {}/{} beta {:.3f} {} | weights v{} | collected {}/{} | store {} ({:.1f} MB)\n"
        "         ingest {:.1f} traj/s {:.0f} steps/s {:.2f} MB/s | train {:.0f} samples/s loss {:.4f} | lag "
        "{:.1f}/{:.2f}/{:.1f} | refused {} dup {} | {:.0f} MB\n",
        l->iteration, l->iterations, l->beta, LearnerPhase(l->phase), l->policy_version, l->collected, l->update_size,
        l->stored, l->store_bytes / 1e6, l->ingest_trajectories_per_s, l->ingest_steps_per_s, l->ingest_mb_per_s,
        l->train_samples_per_s, l->loss, l->lag_min, l->lag_mean, l->lag_max, l->refused, l->duplicates, l->rss_mb);
  }
  out += fmt::format("{:>6} {:<10} {:>5} {:>8} {:>4} {:>9} {:>7} {:>7} {:>6} {:>6} {:>6} {:>6} {:>7} {:>7}\n", "actor",
                     "state", "iter", "steps/s", "ver", "lag", "episodes", "outbox", "render", "label", "infer", "wait",
                     "RSS MB", "refused");
  for (const auto& [id, a] : actors) {
    const auto& s = a.first;
    const double age = std::chrono::duration<double>(Clock::now() - a.second).count();
    const long lag = l ? static_cast<long>(l->policy_version) - static_cast<long>(s.policy_version) : 0;
    out += fmt::format(
        "{:>6} {:<10} {:>5} {:>8.1f} {:>4} {:>9} {:>7} {:>7} {:>5.0f}% {:>5.0f}% {:>5.0f}% {:>5.0f}% {:>7.0f} "
        "{:>7}{}\n",
        fmt::format("{}{}", s.eval_actor ? "e" : "", id), ActorState(s.state), s.iteration, s.steps_per_s,
        s.policy_version, lag, s.episodes, s.outbox, 100 * s.share_render, 100 * s.share_label, 100 * s.share_inference,
        100 * s.share_waiting, s.rss_mb, s.refused,
        age > wire::kLivenessSeconds ? fmt::format("  (silent {:.0f} s)", age) : "");
  }
  return out;
}

Status RunTop(const TopArgs& a) {
  LAW_RETURN_IF_ERROR(wire::CheckRunName(a.run));
  LAW_ASSIGN_OR_RETURN(auto pp, wire::Participant::Create(a.domain, a.run));
  LAW_ASSIGN_OR_RETURN(auto lr, wire::Reader<law_wire_LearnerStatus>::Create(*pp));
  LAW_ASSIGN_OR_RETURN(auto ar, wire::Reader<law_wire_ActorStatus>::Create(*pp, wire::kAnyActorPartition));
  std::optional<law_wire_LearnerStatus> learner;
  std::map<uint32_t, std::pair<law_wire_ActorStatus, Clock::time_point>> actors;
  std::map<std::string, uint64_t> ignored;  // refused samples by kind
  const bool tty = isatty(STDOUT_FILENO) && !a.once;
  const auto t0 = Clock::now();
  core::InstallStopSignals();
  while (!core::StopRequested()) {
    const auto next = Clock::now() + std::chrono::seconds(1);
    while (Clock::now() < next && !core::StopRequested()) {
      // Every sample is checked before use (common/wire/contract.h); the view keeps
      // numbers only, and a refused sample is counted by kind, not shown.
      LAW_RETURN_IF_ERROR(lr.Take([&](const law_wire_LearnerStatus& s) {
                              if (auto r = wire::CheckLearnerStatus(s))
                                ++ignored[store::Name(r->kind)];
                              else
                                learner = s;
                            }).status());
      LAW_RETURN_IF_ERROR(ar.Take([&](const law_wire_ActorStatus& s) {
                              if (auto r = wire::CheckActorStatus(s, 0))
                                ++ignored[store::Name(r->kind)];
                              else if (actors.size() < 4096 || actors.count(s.actor_id))
                                actors[s.actor_id] = {s, Clock::now()};
                            }).status());
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const std::string v = View(a.run, learner ? &*learner : nullptr, actors, ignored);
    if (a.once) {
      if (std::chrono::duration<double>(Clock::now() - t0).count() < a.wait) continue;
      std::fputs(v.c_str(), stdout);
      return learner || !actors.empty() ? Status::Ok()
                                        : Status::NotFound("no status on {} within {} s",
                                                           wire::TopicName(a.run, wire::Topic::kLearnerStatus), a.wait);
    }
    std::fputs(tty ? ("\033[H\033[2J" + v).c_str() : (v + "\n").c_str(), stdout);
    std::fflush(stdout);
  }
  return Status::Ok();
}

}  // namespace

void RegisterTopCommand(CLI::App& app) {
  auto a = std::make_shared<TopArgs>();
  auto* t = app.add_subcommand("top", "live view of a running service (learner and actors) from its status topics");
  t->add_option("--run", a->run, "run name (the topic prefix the learner and actors use)")->required();
  t->add_option("--domain", a->domain, "DDS domain id (default: the CYCLONEDDS_URI configuration's)");
  t->add_flag("--once", a->once, "print one view after --wait seconds and exit");
  t->add_option("--wait", a->wait, "with --once: seconds to listen first");
  t->callback([a] { Finish(RunTop(*a)); });
}

}  // namespace law::tools
