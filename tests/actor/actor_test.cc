#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include "actor/collector.h"
#include "actor/outbox.h"
#include "actor/policy_agent.h"
#include "actor/policy_eval.h"
#include "actor/sender.h"
#include "common/core/process.h"
#include "common/datagen/generator.h"
#include "common/store/checkpoint.h"
#include "tests/testing/datasets.h"
#include "tests/testing/fixtures.h"

namespace law::actor {
namespace {

namespace fs = std::filesystem;

// These tests run the policy as `law` does: the same process tuning
// (common/core/process.h: allocator, BLAS threads).
class TrainingProcess : public ::testing::Environment {
 public:
  void SetUp() override { core::TuneProcessForPolicy(); }
};
const auto* const kTrainingProcess = ::testing::AddGlobalTestEnvironment(new TrainingProcess);

TEST(Supervision, ParsesSingleAndMixtures) {
  auto both = ParseSupervision("goal+law-pano");
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->mix, Supervision::Mix::kBoth);
  EXPECT_EQ(both->Name(), "goal+law-pano");
  auto either = ParseSupervision("goal|law-4");
  ASSERT_TRUE(either.ok());
  EXPECT_EQ(either->mix, Supervision::Mix::kEither);
  EXPECT_EQ(either->second->n, 4);
  EXPECT_FALSE(ParseSupervision("goal+nothing").ok());
}

Outbox::Entry Bytes(size_t n) {
  Outbox::Entry e;
  e.bytes.assign(n, 'x');
  return e;
}

TEST(Outbox, KeepsEveryTrajectoryUntilAnAckCoversIt) {
  Outbox box;
  for (uint64_t seq : {0, 1, 2, 3}) box.Add(seq, Bytes(10));
  EXPECT_EQ(box.bytes(), 40u);
  const uint64_t above[] = {3};
  EXPECT_EQ(box.OnAck(store::DurableSeqs::From(1, above, 1)), 2u);  // 0 (below the watermark) and 3
  EXPECT_TRUE(box.Has(1));
  EXPECT_TRUE(box.Has(2));
  EXPECT_FALSE(box.Has(3));
  EXPECT_EQ(box.bytes(), 20u);
  EXPECT_EQ(box.OnAck(store::DurableSeqs::From(3, nullptr, 0)), 2u);
  EXPECT_TRUE(box.empty());
  EXPECT_EQ(box.bytes(), 0u);
}

TEST(Outbox, SendsOnceThenAgainAfterResendSecondsOrToANewLearner) {
  Outbox box;
  std::vector<std::pair<uint64_t, size_t>> sent;  // (seq, bytes)
  core::Status next = core::Status::Ok();
  auto send = [&](uint64_t seq, const Outbox::Entry& e) {
    sent.push_back({seq, e.bytes.size()});
    return next;
  };
  const TimePoint t0 = core::SteadyClock::now();
  box.Add(5, Bytes(3));
  box.Add(6, Bytes(4));
  ASSERT_TRUE(box.Send(5, /*incarnation=*/1, t0, send).ok());
  ASSERT_TRUE(box.Send(6, 1, t0, send).ok());
  EXPECT_EQ(sent.size(), 2u);
  ASSERT_TRUE(box.Resend(1, 10.0, t0 + std::chrono::seconds(5), send).ok());
  EXPECT_EQ(sent.size(), 2u);  // not due yet
  ASSERT_TRUE(box.Resend(1, 10.0, t0 + std::chrono::seconds(11), send).ok());
  EXPECT_EQ(sent.size(), 4u);  // both again, in seq order
  EXPECT_EQ(sent[2].first, 5u);
  EXPECT_EQ(sent[3].first, 6u);
  ASSERT_TRUE(box.Resend(2, 10.0, t0 + std::chrono::seconds(12), send).ok());
  EXPECT_EQ(sent.size(), 6u);                   // a restarted learner (incarnation 2) gets everything at once
  EXPECT_FALSE(box.Send(9, 2, t0, send).ok());  // not in the box
}

TEST(Outbox, AWriteThatTimesOutHoldsTheWireForASecond) {
  Outbox box;
  int writes = 0;
  core::Status next = core::Status::Unavailable("readers are behind");
  auto send = [&](uint64_t, const Outbox::Entry&) {
    ++writes;
    return next;
  };
  const TimePoint t0 = core::SteadyClock::now();
  for (uint64_t seq : {1, 2, 3}) box.Add(seq, Bytes(1));
  ASSERT_TRUE(box.Send(1, 1, t0, send).ok());  // timed out: kept, wire blocked
  EXPECT_TRUE(box.Blocked(t0 + std::chrono::milliseconds(500)));
  ASSERT_TRUE(box.Resend(1, 10.0, t0 + std::chrono::milliseconds(500), send).ok());
  EXPECT_EQ(writes, 1);  // nothing written while blocked
  next = core::Status::Ok();
  ASSERT_TRUE(box.Resend(1, 10.0, t0 + std::chrono::milliseconds(1100), send).ok());
  EXPECT_EQ(writes, 4);  // unblocked: 1 (never delivered), 2 and 3
  EXPECT_FALSE(box.Blocked(t0 + std::chrono::milliseconds(1100)));
  next = core::Status::Internal("broken");
  box.Add(4, Bytes(1));
  EXPECT_EQ(box.Send(4, 1, t0 + std::chrono::seconds(2), send).code(), core::StatusCode::kInternal);
  EXPECT_TRUE(box.Has(4));  // an error is returned, the entry kept
}

TEST(Outbox, AnEntryAlreadyAckedWhenItArrivesIsDropped) {
  // The sending thread writes, the learner acks, and only then does the entry
  // reach the box: the ack must not leave it there to be resent forever.
  Outbox box;
  const uint64_t above[] = {9};
  EXPECT_EQ(box.OnAck(store::DurableSeqs::From(5, above, 1)), 0u);
  box.Add(4, Bytes(3));  // below the watermark
  box.Add(9, Bytes(3));  // in the ack's list
  EXPECT_TRUE(box.empty());
  EXPECT_EQ(box.bytes(), 0u);
  box.Add(5, Bytes(3));  // not covered
  box.Add(8, Bytes(2));
  EXPECT_EQ(box.size(), 2u);
  EXPECT_EQ(box.bytes(), 5u);
  EXPECT_EQ(box.OnAck(store::DurableSeqs::From(6, nullptr, 0)), 1u);  // a later ack drops 5 and forgets 9's listing
  box.Add(9, Bytes(1));
  EXPECT_TRUE(box.Has(9));
}

store::TrajectoryRecord SmallRecord(uint64_t seq, int steps) {
  store::TrajectoryRecord r;
  r.episode_id = "ep" + std::to_string(seq);
  r.scene_id = "house";
  r.seq = seq;
  r.depth_size = r.rgb_size = 2;
  r.dagger_iteration = 3;
  r.policy_version = 7;
  r.oracle = "law-pano";
  for (int i = 0; i < steps; ++i) {
    store::StepRecord st;
    st.depth.assign(4, static_cast<uint16_t>(100 + i));
    st.rgb.assign(12, static_cast<uint8_t>(i));
    st.oracle_action = st.taken_action = 1;
    r.steps.push_back(st);
  }
  return r;
}

// Takes from `s` until `n` entries came back (or 10 s pass).
std::vector<Sender::Done> TakeN(Sender& s, size_t n, core::Status* st) {
  std::vector<Sender::Done> done;
  const auto t0 = core::SteadyClock::now();
  while (done.size() < n && core::SecondsSince(t0) < 10) {
    *st = s.Take(&done);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return done;
}

TEST(Sender, EncodesAndWritesEachRecordInOrderOnItsThread) {
  std::mutex mu;
  std::vector<std::tuple<uint64_t, uint64_t, std::thread::id>> writes;  // (run, seq, thread)
  Sender sender([&](uint64_t run_id, uint64_t seq, const Outbox::Entry&) {
    std::lock_guard<std::mutex> lock(mu);
    writes.emplace_back(run_id, seq, std::this_thread::get_id());
    return core::Status::Ok();
  });
  EXPECT_TRUE(sender.idle());
  const auto before = core::SteadyClock::now();
  for (uint64_t seq : {3, 1, 2}) sender.Submit(SmallRecord(seq, 5), /*run_id=*/42, /*incarnation=*/8);
  core::Status st;
  auto done = TakeN(sender, 3, &st);
  ASSERT_TRUE(st.ok()) << st.ToString();
  ASSERT_EQ(done.size(), 3u);
  EXPECT_TRUE(sender.idle());
  EXPECT_EQ(sender.queued_bytes(), 0u);
  std::vector<uint64_t> order;
  for (const auto& d : done) {
    order.push_back(d.seq);
    EXPECT_FALSE(d.blocked);
    EXPECT_EQ(d.entry.sent_to, 8u);  // written, to that learner
    EXPECT_GE(d.entry.sent, before);
    EXPECT_EQ(d.entry.iteration, 3u);
    EXPECT_EQ(d.entry.policy_version, 7u);
    auto back = store::DecodeTrajectory(d.entry.bytes, "test");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->seq, d.seq);
    ASSERT_EQ(back->steps.size(), 5u);
    EXPECT_EQ(back->steps[4].depth[0], 104);
    EXPECT_EQ(back->steps[4].rgb[11], 4);
  }
  EXPECT_EQ(order, (std::vector<uint64_t>{3, 1, 2}));  // submission order
  ASSERT_EQ(writes.size(), 3u);
  for (const auto& [run, seq, tid] : writes) {
    EXPECT_EQ(run, 42u);
    EXPECT_NE(tid, std::this_thread::get_id());  // not on the submitting thread
  }
}

TEST(Sender, ATimeoutHoldsWritesForASecondAndAnErrorStopsThem) {
  std::atomic<int> writes{0};
  std::atomic<int> mode{1};  // 0 ok, 1 timeout, 2 error
  Sender sender([&](uint64_t, uint64_t, const Outbox::Entry&) {
    ++writes;
    if (mode == 1) return core::Status::Unavailable("readers are behind");
    if (mode == 2) return core::Status::Internal("broken");
    return core::Status::Ok();
  });
  sender.Submit(SmallRecord(0, 2), 1, 1);
  core::Status st;
  auto done = TakeN(sender, 1, &st);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(st.ok());  // a timeout is not an error: the outbox resends
  EXPECT_TRUE(done[0].blocked);
  EXPECT_EQ(done[0].entry.sent_to, 0u);  // not written
  EXPECT_FALSE(done[0].entry.bytes.empty());
  mode = 0;
  sender.Submit(SmallRecord(1, 2), 1, 1);  // within the second: encoded, not written
  done = TakeN(sender, 1, &st);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(writes, 1);
  EXPECT_EQ(done[0].entry.sent_to, 0u);
  EXPECT_FALSE(done[0].blocked);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  mode = 2;
  sender.Submit(SmallRecord(2, 2), 1, 1);
  done = TakeN(sender, 1, &st);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(writes, 2);
  EXPECT_EQ(st.code(), core::StatusCode::kInternal);
  EXPECT_NE(st.ToString().find("seq 2"), std::string::npos) << st.ToString();
  mode = 0;
  sender.Submit(SmallRecord(3, 2), 1, 1);  // after an error nothing more is written
  done = TakeN(sender, 1, &st);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(writes, 2);
  EXPECT_FALSE(st.ok());
}

// One small generated house shared by the collector tests.
class CollectorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string((fs::temp_directory_path() / ("law_collector_" + std::to_string(::getpid()))).string());
    auto s = datagen::GenerateDataset(testing::SmallDataset(*dir_, 1, 5, 0, 21));
    setup_ = new core::Status(s.ok() ? core::Status::Ok() : s.status());
  }
  // A failed set-up fails every test (gtest would only skip them).
  void SetUp() override { ASSERT_TRUE(setup_->ok()) << setup_->ToString(); }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete setup_;
  }
  static eval::SplitWorlds Split() { return std::move(eval::OpenSplit(*dir_, "train")).value(); }
  static policy::PolicyConfig SmallPolicy() { return law::testing::SmallDatasetPolicy(); }
  // Steps until idle, swapping in `swap_version` after `swap_after` steps (0 = never).
  static std::vector<store::TrajectoryRecord> RunToIdle(Collector& c, int swap_after = 0, uint64_t swap_version = 0) {
    std::vector<store::TrajectoryRecord> out;
    for (int step = 1; !c.idle(); ++step) {
      EXPECT_TRUE(c.Step(&out).ok());
      if (step == swap_after) c.SetPolicyVersion(swap_version);
      if (step > 10000) break;
    }
    return out;
  }
  // The split's episode that record `r` ran (null when there is none).
  static const episodes::Episode* EpisodeOf(const eval::SplitWorlds& split, const store::TrajectoryRecord& r) {
    const auto& eps = split.split.data.episodes;
    auto ep = std::find_if(eps.begin(), eps.end(), [&](const auto& e) { return e.episode_id == r.episode_id; });
    return ep == eps.end() ? nullptr : &*ep;
  }
  // The oracle `spec` for the episode of record `r`, on its scene's navmesh.
  static std::unique_ptr<oracle::Oracle> OracleFor(const eval::SplitWorlds& split, const store::TrajectoryRecord& r,
                                                   const oracle::OracleSpec& spec) {
    const auto& nav = (*split.worlds->Get(r.scene_id))->navmesh();
    return std::move(oracle::MakeOracle(spec, nav, *EpisodeOf(split, r), split.split.Gt(r.episode_id))).value();
  }
  static std::string* dir_;
  static core::Status* setup_;
};
std::string* CollectorTest::dir_ = nullptr;
core::Status* CollectorTest::setup_ = nullptr;

IterationPlan Plan(int iteration, int64_t episodes, double beta = 1.0) {
  IterationPlan p;
  p.iteration = iteration;
  p.beta = beta;
  p.supervision = *ParseSupervision("law-pano");
  p.first_draw = static_cast<uint64_t>(iteration) * static_cast<uint64_t>(episodes);
  p.episodes = episodes;
  return p;
}

TEST_F(CollectorTest, StepsUntilThePlanIsDoneAndKeysEveryDraw) {
  auto split = Split();
  CollectorOptions o;
  o.envs = 3;
  o.threads = 2;
  o.max_steps = 60;
  o.seed = 5;
  o.actor_id = 2;
  o.run_id = 77;
  Collector c(split, nullptr, 16, 16, o);
  ASSERT_TRUE(c.Begin(Plan(1, 7)).ok());
  EXPECT_EQ(c.running(), 3);
  auto recs = RunToIdle(c);
  ASSERT_EQ(recs.size(), 7u);
  std::set<uint64_t> seqs;
  std::multiset<std::string> ids;
  for (const auto& r : recs) {
    seqs.insert(r.seq);
    ids.insert(r.episode_id);
    EXPECT_EQ(r.actor_id, 2u);
    EXPECT_EQ(r.run_id, 77u);
    EXPECT_EQ(r.dagger_iteration, 1);
    EXPECT_EQ(r.depth_size, 16);
    ASSERT_FALSE(r.steps.empty());
    EXPECT_EQ(r.steps[0].prev_action, -1);
    EXPECT_EQ(r.steps[0].depth.size(), 256u);
    EXPECT_EQ(r.steps[0].rgb.size(), 768u);
    for (size_t t = 0; t < r.steps.size(); ++t) {
      EXPECT_EQ(r.steps[t].taken_action, r.steps[t].oracle_action);  // beta 1: the expert acts
      if (t > 0) {
        EXPECT_EQ(r.steps[t].prev_action, r.steps[t - 1].taken_action);
      }
    }
  }
  for (uint64_t j = 7; j < 14; ++j) EXPECT_TRUE(seqs.count(j)) << j;  // plan 1 of 7: draws 7..13
  EXPECT_EQ(c.next_draw(), 14u);                                      // where a following plan continues
  // 5 episodes: draws 7..13 of the endless sequence cover passes 1 and 2; no episode
  // appears 3 times in 7 draws over two passes of 5.
  for (const auto& id : ids) EXPECT_LE(ids.count(id), 2u);
  // Every phase took time (no policy here: no inference).
  EXPECT_GT(c.times().render_step, 0);
  EXPECT_GT(c.times().label, 0);
  EXPECT_EQ(c.times().inference, 0);
  // Drain: the running episodes finish, no new one starts.
  ASSERT_TRUE(c.Begin(Plan(2, 7)).ok());
  std::vector<store::TrajectoryRecord> out;
  ASSERT_TRUE(c.Step(&out).ok());
  c.Drain();
  auto rest = RunToIdle(c);
  EXPECT_EQ(out.size() + rest.size(), 3u);  // the three slots' episodes only
}

TEST_F(CollectorTest, RecordedViewsAreTheViewsAtTheRecordedPoses) {
  // What the policy trains on must be what an evaluation agent sees at the same pose.
  auto split = Split();
  CollectorOptions o;
  o.envs = 2;
  o.max_steps = 20;
  Collector c(split, nullptr, 12, 16, o);  // different depth and RGB sizes
  ASSERT_TRUE(c.Begin(Plan(0, 2)).ok());
  auto recs = RunToIdle(c);
  ASSERT_EQ(recs.size(), 2u);
  for (const auto& r : recs) {
    auto world = *split.worlds->Get(r.scene_id);
    for (size_t t = 0; t < r.steps.size(); t += 5) {
      const auto& s = r.steps[t];
      std::vector<float> depth(12 * 12);
      std::vector<uint8_t> rgb(16 * 16 * 3);
      ASSERT_TRUE(render::RenderRgbd(world->renderer(), s.pose, 12, 16, 90, depth.data(), rgb.data()).ok());
      ASSERT_EQ(s.depth.size(), depth.size());
      for (size_t i = 0; i < depth.size(); ++i) ASSERT_EQ(s.depth[i], store::QuantizeDepth(depth[i])) << t << " " << i;
      ASSERT_EQ(s.rgb, rgb) << "step " << t;
    }
  }
}

TEST_F(CollectorTest, RecordedLabelsAndProgressAreTheOraclesAtTheRecordedPoses) {
  // The collector asks the navmesh for geodesic(pose, goal) once a step and hands it
  // to both oracles and to the progress target: each must equal its own query.
  auto split = Split();
  CollectorOptions o;
  o.envs = 2;
  o.max_steps = 40;
  Collector c(split, nullptr, 8, 8, o);
  IterationPlan plan = Plan(0, 4);
  plan.supervision = *ParseSupervision("law-pano+law-2");
  ASSERT_TRUE(c.Begin(plan).ok());
  auto recs = RunToIdle(c);
  ASSERT_EQ(recs.size(), 4u);
  size_t steps = 0, progressed = 0;
  for (const auto& r : recs) {
    const episodes::Episode* ep = EpisodeOf(split, r);
    ASSERT_NE(ep, nullptr) << r.episode_id;
    const auto& nav = (*split.worlds->Get(r.scene_id))->navmesh();
    auto pano = OracleFor(split, r, *oracle::ParseOracle("law-pano"));
    auto two = OracleFor(split, r, *oracle::ParseOracle("law-2"));
    const float start = std::max(1e-3f, nav.GeodesicDistance(ep->start_position, ep->goal()));
    for (const auto& st : r.steps) {
      EXPECT_EQ(st.oracle_action, static_cast<int>(*pano->Label(st.pose)));
      EXPECT_EQ(st.oracle_action_2, static_cast<int>(*two->Label(st.pose)));
      const float want = std::clamp(1.0f - nav.GeodesicDistance(st.pose.position, ep->goal()) / start, 0.0f, 1.0f);
      EXPECT_FLOAT_EQ(st.progress, want);
      progressed += st.progress > 0;
      ++steps;
    }
  }
  EXPECT_GT(progressed, steps / 2);  // the expert heads for the goal: progress is not all zero
}

TEST_F(CollectorTest, TheStopRadiusReachesTheOracles) {
  // dagger.stop_radius 1.5: teacher-forced episodes end with STOP within 1.5 m of the
  // goal, earlier than at 0.5 m, and every label is that of a 1.5 m oracle.
  auto split = Split();
  auto collect = [&](float radius) {
    CollectorOptions o;
    o.envs = 2;
    o.max_steps = agent::kMaxSteps;  // the expert ends every episode with STOP
    o.stop_radius = radius;
    Collector c(split, nullptr, 8, 8, o);
    IterationPlan plan = Plan(0, 4);
    plan.supervision = *ParseSupervision("law-pano");
    EXPECT_TRUE(c.Begin(plan).ok());
    return RunToIdle(c);
  };
  auto near = collect(agent::kGoalRadius), wide = collect(1.5f);
  ASSERT_EQ(near.size(), 4u);
  ASSERT_EQ(wide.size(), 4u);
  std::map<std::string, size_t> near_steps;  // the records come in the order they finished
  for (const auto& r : near) near_steps[r.episode_id] = r.steps.size();
  int beyond_half_a_metre = 0;
  for (const auto& r : wide) {
    ASSERT_EQ(near_steps.count(r.episode_id), 1u) << r.episode_id;
    const episodes::Episode* ep = EpisodeOf(split, r);
    ASSERT_NE(ep, nullptr);
    const auto& nav = (*split.worlds->Get(r.scene_id))->navmesh();
    oracle::OracleSpec spec = *oracle::ParseOracle("law-pano");
    spec.stop_radius = 1.5f;
    auto o15 = OracleFor(split, r, spec);
    for (const auto& st : r.steps) EXPECT_EQ(st.oracle_action, static_cast<int>(*o15->Label(st.pose)));
    ASSERT_FALSE(r.steps.empty());
    ASSERT_EQ(r.steps.back().oracle_action, static_cast<int>(agent::Action::kStop)) << r.episode_id;
    const float end = nav.GeodesicDistance(r.steps.back().pose.position, ep->goal());
    EXPECT_LE(end, 1.5f + 1e-4f);
    beyond_half_a_metre += end > agent::kGoalRadius;
    EXPECT_LT(r.steps.size(), near_steps[r.episode_id]) << r.episode_id;  // it stops sooner
  }
  EXPECT_GT(beyond_half_a_metre, 0);
}

TEST_F(CollectorTest, TheLawLookaheadReachesTheOracles) {
  // dagger.law_lookahead 1.0: every label of a teacher-forced law-step episode is
  // that of a 1.0 m look-ahead oracle at its pose, and some differ from LAW's 0.5 m rule.
  auto split = Split();
  CollectorOptions o;
  o.envs = 2;
  o.max_steps = agent::kMaxSteps;
  o.law_lookahead = 1.0f;
  Collector c(split, nullptr, 8, 8, o);
  IterationPlan plan = Plan(0, 4);
  plan.supervision = *ParseSupervision("law-step");
  ASSERT_TRUE(c.Begin(plan).ok());
  auto records = RunToIdle(c);
  ASSERT_EQ(records.size(), 4u);
  int labels = 0, unlike_the_rule = 0;
  for (const auto& r : records) {
    ASSERT_NE(EpisodeOf(split, r), nullptr) << r.episode_id;
    oracle::OracleSpec spec = *oracle::ParseOracle("law-step");
    auto rule = OracleFor(split, r, spec);
    spec.lookahead = 1.0f;
    auto far = OracleFor(split, r, spec);
    for (const auto& st : r.steps) {
      EXPECT_EQ(st.oracle_action, static_cast<int>(*far->Label(st.pose)));
      unlike_the_rule += st.oracle_action != static_cast<int>(*rule->Label(st.pose));
      ++labels;
    }
  }
  EXPECT_GT(labels, 0);
  EXPECT_GT(unlike_the_rule, 0);
}

TEST_F(CollectorTest, SkippedDrawsAreNotCollectedAgainAndTheOrderIsDerived) {
  auto split = Split();
  CollectorOptions o;
  o.envs = 2;
  o.threads = 1;
  o.max_steps = 40;
  o.seed = 9;
  auto collect = [&](std::set<uint64_t> skip, uint32_t actor) {  // draws 0..4
    o.actor_id = actor;
    Collector c(split, nullptr, 16, 16, o);
    auto plan = Plan(0, 5);
    plan.skip = std::move(skip);
    EXPECT_TRUE(c.Begin(plan).ok());
    std::map<uint64_t, std::string> by_draw;
    for (const auto& r : RunToIdle(c)) by_draw[r.seq] = r.episode_id;
    return by_draw;
  };
  auto all = collect({}, 0);
  ASSERT_EQ(all.size(), 5u);
  auto rest = collect({0, 3}, 0);
  ASSERT_EQ(rest.size(), 3u);
  for (const auto& [draw, id] : rest) {
    EXPECT_NE(draw, 0u);
    EXPECT_NE(draw, 3u);
    EXPECT_EQ(id, all[draw]);  // the same draw is the same episode: (seed, actor, pass) only
  }
  EXPECT_NE(collect({}, 1), all);  // another actor, another order
}

TEST_F(CollectorTest, GreedyCollectionWalksAsTheEvaluatorDoes) {
  // dagger.sample_actions false at beta 0: the policy takes its most likely action at
  // every step, so each collected episode is the greedy evaluator's walk of it, action
  // for action; sampled (the default), the same policy walks otherwise.
  auto split = Split();
  auto policy = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  auto collect = [&](bool sample) {
    CollectorOptions o;
    o.envs = 2;
    o.threads = 1;
    o.max_steps = 30;
    o.seed = 3;
    o.sample_actions = sample;
    Collector c(split, policy.get(), 16, 16, o);
    EXPECT_TRUE(c.Begin(Plan(0, 5, /*beta=*/0.0)).ok());
    std::map<std::string, std::vector<int>> taken;
    for (const auto& r : RunToIdle(c))
      for (const auto& st : r.steps) taken[r.episode_id].push_back(st.taken_action);
    return taken;
  };
  const auto greedy = collect(false), sampled = collect(true);
  PolicyEvalOptions eo;
  eo.envs = 1;
  eo.max_steps = 30;
  eo.progress = false;
  auto evaluated = EvaluatePolicy(split, *policy, eo);
  ASSERT_TRUE(evaluated.ok()) << evaluated.status().ToString();
  int compared = 0;
  for (const auto& r : *evaluated) {
    auto it = greedy.find(r.episode_id);
    if (it == greedy.end()) continue;
    EXPECT_EQ(it->second, r.actions) << r.episode_id;
    ++compared;
  }
  EXPECT_GT(compared, 0);
  EXPECT_NE(sampled, greedy);
}

TEST_F(CollectorTest, NewWeightsBetweenStepsReachTheEpisodesStartedAfter) {
  auto split = Split();
  auto policy = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  CollectorOptions o;
  o.envs = 2;
  o.threads = 1;
  o.max_steps = 30;
  o.seed = 3;
  Collector c(split, policy.get(), 16, 16, o);
  auto plan = Plan(0, 6, /*beta=*/0.0);
  plan.policy_version = 4;
  ASSERT_TRUE(c.Begin(plan).ok());
  // Swap after the first step: both first episodes started at version 4, later ones at 9.
  auto weights = policy->ExportWeights();
  std::vector<store::TrajectoryRecord> out;
  ASSERT_TRUE(c.Step(&out).ok());
  ASSERT_TRUE(policy->ImportWeights(weights).ok());
  c.SetPolicyVersion(9);
  auto rest = RunToIdle(c);
  out.insert(out.end(), rest.begin(), rest.end());
  ASSERT_EQ(out.size(), 6u);
  std::map<uint64_t, uint64_t> version;
  int policy_actions = 0, steps = 0;
  for (const auto& r : out) {
    version[r.seq] = r.policy_version;
    for (const auto& s : r.steps) {
      policy_actions += s.taken_action != s.oracle_action;
      ++steps;
    }
  }
  EXPECT_EQ(version[0], 4u);
  EXPECT_EQ(version[1], 4u);
  for (uint64_t j = 2; j < 6; ++j) EXPECT_EQ(version[j], 9u) << j;
  // beta 0: the (untrained) policy acts, so its actions differ from the oracle's somewhere.
  EXPECT_GT(policy_actions, 0);
  EXPECT_GT(steps, 0);
}

// Three environments on one thread, episodes of at most 40 steps.
CollectorOptions ThreeEnvs(uint64_t seed) {
  CollectorOptions o;
  o.envs = 3;
  o.threads = 1;
  o.max_steps = 40;
  o.seed = seed;
  return o;
}

// A policy that counts what the collector asks of it, acting through a real one.
class CountingPolicy : public policy::ActingPolicy {
 public:
  explicit CountingPolicy(policy::ActingPolicy* p) : p_(p) {}
  const policy::PolicyConfig& config() const override { return p_->config(); }
  int64_t num_parameters() const override { return p_->num_parameters(); }
  int64_t num_trained_parameters() const override { return p_->num_trained_parameters(); }
  void ResetStates(int n) override { p_->ResetStates(n); }
  core::Status StartEpisode(int env, const std::vector<int>& tokens) override {
    ++starts;
    return p_->StartEpisode(env, tokens);
  }
  core::Result<std::vector<int>> Act(const std::vector<int>& envs, const std::vector<const float*>& depth,
                                     const std::vector<const uint8_t*>& rgb, const std::vector<int>& prev, bool sample,
                                     core::Rng* rng) override {
    ++acts;
    return p_->Act(envs, depth, rgb, prev, sample, rng);
  }
  core::Status ImportWeights(const std::string& bytes) override { return p_->ImportWeights(bytes); }
  core::Status CopyWeightsFrom(const policy::ActingPolicy& other) override { return p_->CopyWeightsFrom(other); }
  int starts = 0, acts = 0;

 private:
  policy::ActingPolicy* p_;
};

TEST_F(CollectorTest, AtBetaOneThePolicyIsNeverAskedAndTheRecordsAreTheSame) {
  // Teacher forcing: the expert takes every action, so neither the instruction
  // encoder nor the forward pass runs, and the records are those of a collector
  // that has no policy at all.
  auto split = Split();
  auto real = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  CountingPolicy counting(real.get());
  const CollectorOptions o = ThreeEnvs(8);
  Collector with(split, &counting, 16, 16, o), without(split, nullptr, 16, 16, o);
  ASSERT_TRUE(with.Begin(Plan(0, 5)).ok());
  ASSERT_TRUE(without.Begin(Plan(0, 5)).ok());
  auto a = RunToIdle(with), b = RunToIdle(without);
  EXPECT_EQ(counting.starts, 0);
  EXPECT_EQ(counting.acts, 0);
  EXPECT_EQ(with.times().inference, 0);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), 5u);
  auto by_seq = [](std::vector<store::TrajectoryRecord>& v) {
    std::sort(v.begin(), v.end(), [](const auto& x, const auto& y) { return x.seq < y.seq; });
  };
  by_seq(a);
  by_seq(b);
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].steps.size(), b[i].steps.size()) << a[i].seq;
    for (size_t t = 0; t < a[i].steps.size(); ++t) EXPECT_EQ(a[i].steps[t].taken_action, b[i].steps[t].taken_action);
  }
}

TEST_F(CollectorTest, APlanBelowBetaOneActsOnlyForItsOwnEpisodes) {
  // Async mode: a plan at beta 0 begins while beta-1 episodes of the previous plan
  // still run. The forward pass takes only the slots of beta-0 episodes, each of
  // which was started in the policy; the beta-1 episodes finish under the expert.
  auto split = Split();
  auto real = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  CountingPolicy counting(real.get());
  Collector c(split, &counting, 16, 16, ThreeEnvs(9));
  ASSERT_TRUE(c.Begin(Plan(0, 3)).ok());  // beta 1: three episodes, one per slot
  std::vector<store::TrajectoryRecord> out;
  ASSERT_TRUE(c.Step(&out).ok());
  ASSERT_TRUE(c.Begin(Plan(1, 4, /*beta=*/0.0)).ok());
  auto rest = RunToIdle(c);
  out.insert(out.end(), rest.begin(), rest.end());
  ASSERT_EQ(out.size(), 7u);
  int expert_only = 0, policy_acted = 0;
  for (const auto& r : out) {
    bool all_expert = true;
    for (const auto& s : r.steps) all_expert &= s.taken_action == s.oracle_action;
    if (r.dagger_iteration == 0) {
      EXPECT_TRUE(all_expert) << r.seq;  // beta 1
      ++expert_only;
    } else {
      policy_acted += !all_expert;
    }
  }
  EXPECT_EQ(expert_only, 3);
  EXPECT_GT(policy_acted, 0);     // beta 0: the untrained policy took some actions
  EXPECT_EQ(counting.starts, 4);  // the four beta-0 episodes only
  EXPECT_GT(counting.acts, 0);    // and none failed: the real policy refuses an env with no episode started
}

TEST_F(CollectorTest, TheRecordsDoNotDependOnTheThreadCount) {
  // Labelling and recording run on the collector's pool, each slot writing only its
  // own state: one thread and three give byte-identical records, the beta coin flips
  // and the policy's sampled actions included.
  // At beta 1 the whole step is one pass over the pool; below it the forward pass
  // splits it in two, and each part's time is accounted either way.
  auto split = Split();
  auto p1 = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  auto p3 = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  CollectorOptions o1 = ThreeEnvs(10), o3 = ThreeEnvs(10);
  o3.threads = 3;
  Collector one(split, p1.get(), 16, 16, o1), three(split, p3.get(), 16, 16, o3);
  for (double beta : {1.0, 0.5}) {
    const int it = beta == 1.0 ? 0 : 1;
    ASSERT_TRUE(one.Begin(Plan(it, 6, beta)).ok());
    ASSERT_TRUE(three.Begin(Plan(it, 6, beta)).ok());
    auto a = RunToIdle(one), b = RunToIdle(three);
    ASSERT_EQ(a.size(), 6u);
    ASSERT_EQ(b.size(), 6u);
    // At beta 1 a slot draws again within a pass, so the order they finish in may
    // differ; each draw's record may not.
    for (auto* v : {&a, &b})
      std::sort(v->begin(), v->end(), [](const auto& x, const auto& y) { return x.seq < y.seq; });
    int mixed = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(store::EncodeTrajectory(a[i]), store::EncodeTrajectory(b[i]))
          << "beta " << beta << ", record " << i << ", seq " << a[i].seq;
      bool expert = false, policy = false;
      for (const auto& s : a[i].steps) (s.taken_action == s.oracle_action ? expert : policy) = true;
      mixed += expert && policy;
    }
    if (beta < 1.0) {
      EXPECT_GT(mixed, 0);  // some episode had both the expert's and the policy's actions
    } else {
      EXPECT_EQ(mixed, 0);
    }
    for (const Collector* c : {&one, &three}) {
      EXPECT_GT(c->times().label, 0);
      EXPECT_GT(c->times().record, 0);
      EXPECT_GT(c->times().render_step, 0);
      EXPECT_EQ(c->times().inference > 0, beta < 1.0);
    }
  }
}

TEST_F(CollectorTest, StepsPerPassChangesNeitherTheRecordsNorTheStepCount) {
  // At beta 1 a pass may take several steps per slot; the records are the same
  // bytes as one step per pass, and Step() counts every labelled step.
  auto split = Split();
  CollectorOptions o1 = ThreeEnvs(10), o8 = ThreeEnvs(10);
  o1.steps_per_pass = 1;
  o8.steps_per_pass = 8;
  o8.threads = 2;  // and slots drawing again within a pass, in whatever order the threads finish
  Collector one(split, nullptr, 16, 16, o1), eight(split, nullptr, 16, 16, o8);
  auto run = [](Collector& c, int* steps, int* calls) {
    std::vector<store::TrajectoryRecord> out;
    while (!c.idle() && *calls < 10000) {
      int n = -1;
      EXPECT_TRUE(c.Step(&out, &n).ok());
      EXPECT_GE(n, 0);
      *steps += n;
      ++*calls;
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.seq < b.seq; });
    return out;
  };
  ASSERT_TRUE(one.Begin(Plan(0, 7)).ok());
  ASSERT_TRUE(eight.Begin(Plan(0, 7)).ok());
  int steps1 = 0, calls1 = 0, steps8 = 0, calls8 = 0;
  auto a = run(one, &steps1, &calls1), b = run(eight, &steps8, &calls8);
  ASSERT_EQ(a.size(), 7u);
  ASSERT_EQ(b.size(), 7u);
  size_t recorded = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(store::EncodeTrajectory(a[i]), store::EncodeTrajectory(b[i])) << "seq " << a[i].seq;
    recorded += a[i].steps.size();
  }
  EXPECT_EQ(steps1, static_cast<int>(recorded));
  EXPECT_EQ(steps8, static_cast<int>(recorded));
  EXPECT_LT(calls8 * 4, calls1);  // far fewer passes
}

TEST_F(CollectorTest, BetaBelowOneWithoutAPolicyIsRefused) {
  auto split = Split();
  Collector c(split, nullptr, 16, 16, CollectorOptions{});
  auto st = c.Begin(Plan(0, 2, 0.5));
  EXPECT_EQ(st.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("needs a policy"), std::string::npos);
  std::vector<store::TrajectoryRecord> out;
  Collector fresh(split, nullptr, 16, 16, CollectorOptions{});
  EXPECT_FALSE(fresh.Step(&out).ok());  // Step before Begin
}

TEST_F(CollectorTest, BatchedEvaluationWithOneSlotIsThePerEpisodePath) {
  // One slot: the batched evaluator runs the same episodes, one after the
  // other, through the same policy; every position and metric must match the
  // per-episode agents (PolicyPool + eval::RunSplit) it replaced.
  auto split = Split();
  auto p = std::move(policy::Policy::Create(SmallPolicy(), 3)).value();
  PolicyEvalOptions o;
  o.envs = 1;
  o.max_steps = 40;
  o.progress = false;
  auto batched = EvaluatePolicy(split, *p, o);
  ASSERT_TRUE(batched.ok()) << batched.status().ToString();
  auto pool = *PolicyPool::Create(SmallPolicy(), p->ExportWeights(), 1);
  eval::EvalOptions eo;
  eo.threads = 1;
  eo.max_steps = 40;
  eo.progress = false;
  auto per_episode = eval::RunSplit(
      split,
      [pool](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) {
        return pool->MakeAgent(ep);
      },
      eo);
  ASSERT_TRUE(per_episode.ok());
  ASSERT_EQ(batched->size(), per_episode->size());
  for (size_t i = 0; i < batched->size(); ++i) {
    const auto& a = (*batched)[i];
    const auto& b = (*per_episode)[i];
    SCOPED_TRACE("episode " + a.episode_id);
    EXPECT_EQ(a.episode_id, b.episode_id);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    for (size_t t = 0; t < a.positions.size(); ++t) EXPECT_LT((a.positions[t] - b.positions[t]).norm(), 1e-5f);
    EXPECT_EQ(a.stopped, b.stopped);
    // One action a step, the same on both paths; STOP only as the last one, and there iff stopped.
    EXPECT_EQ(a.actions, b.actions);
    ASSERT_EQ(a.actions.size() + 1, a.positions.size());
    for (size_t t = 0; t + 1 < a.actions.size(); ++t) EXPECT_NE(a.actions[t], 0) << t;
    EXPECT_EQ(a.actions.back() == 0, a.stopped);
    EXPECT_DOUBLE_EQ(a.metrics.ndtw, b.metrics.ndtw);
    EXPECT_DOUBLE_EQ(a.metrics.ne, b.metrics.ne);
  }
}

TEST_F(CollectorTest, BatchedEvaluationRunsEachChosenEpisodeOnce) {
  auto split = Split();
  auto p = std::move(policy::Policy::Create(SmallPolicy(), 4)).value();
  PolicyEvalOptions o;
  o.envs = 3;  // fewer slots than episodes: slots are reused as episodes end
  o.max_steps = 30;
  o.progress = false;
  o.episodes = {4, 0, 2, 1};
  auto r = EvaluatePolicy(split, *p, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->size(), 4u);
  const auto& eps = split.split.data.episodes;
  for (size_t i = 0; i < r->size(); ++i) {
    const auto& res = (*r)[i];
    EXPECT_EQ(res.episode_id, eps[o.episodes[i]].episode_id);  // results in the order asked
    EXPECT_TRUE(res.status.ok()) << res.status.ToString();
    ASSERT_GE(res.positions.size(), 2u);
    EXPECT_LE(res.positions.size(), 31u);  // the start, then at most max_steps
    EXPECT_LT((res.positions[0] - eps[o.episodes[i]].start_position).norm(), 0.5f);
    // TL is the walked length: at most 0.25 m a step.
    EXPECT_LE(res.metrics.tl, 0.25 * (res.positions.size() - 1) + 1e-4);
  }
  // Two workers (each its own policy of the same weights, 2 slots each) taking
  // from one queue: the same walk for every episode (greedy, slots independent).
  const std::string weights = p->ExportWeights();
  PolicyEvalOptions two = o;
  two.workers = 2;
  two.envs = 2;
  auto again = EvaluatePolicy(
      split,
      [&]() -> core::Result<std::unique_ptr<policy::ActingPolicy>> {
        LAW_ASSIGN_OR_RETURN(auto q, policy::Policy::Create(SmallPolicy(), 0));
        LAW_RETURN_IF_ERROR(q->ImportWeights(weights));
        return std::unique_ptr<policy::ActingPolicy>(std::move(q));
      },
      two);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  for (size_t i = 0; i < r->size(); ++i) {
    EXPECT_EQ((*again)[i].episode_id, (*r)[i].episode_id);
    ASSERT_EQ((*r)[i].positions.size(), (*again)[i].positions.size());
    for (size_t t = 0; t < (*r)[i].positions.size(); ++t)
      EXPECT_LT(((*r)[i].positions[t] - (*again)[i].positions[t]).norm(), 1e-5f);
  }
  // An index outside the split is refused by value.
  o.episodes = {9};
  EXPECT_NE(EvaluatePolicy(split, *p, o).status().message().find("episode index 9 of a split of 5"), std::string::npos);
}

}  // namespace
}  // namespace law::actor
