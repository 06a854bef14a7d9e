// The actors' state machines against an in-memory learner (fake_learner.h):
// join, wait for weights and the ack, collect, pause and drain, a restarted
// learner (the unacked resent to it at once, collection going on from the next
// draw), stop and flush; the evaluation actor's one result per weights version.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <future>
#include <set>

#include "actor/collecting_actor.h"
#include "actor/eval_actor.h"
#include "common/core/fileio.h"
#include "common/datagen/generator.h"
#include "common/eval/evaluator.h"
#include "common/policy/policy.h"
#include "common/store/trajectory.h"
#include "tests/actor/fake_learner.h"
#include "tests/testing/datasets.h"
#include "tests/testing/fixtures.h"

namespace law::actor {
namespace {

namespace fs = std::filesystem;
using testing::FakeLearner;
using wire::ActorState;

class ActorServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string((fs::temp_directory_path() / ("law_actor_service_" + std::to_string(::getpid()))).string());
    auto s = datagen::GenerateDataset(law::testing::SmallDataset(*dir_, 1, 6, 0, 23));
    setup_ = new core::Status(s.ok() ? core::Status::Ok() : s.status());
  }
  void SetUp() override { ASSERT_TRUE(setup_->ok()) << setup_->ToString(); }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete setup_;
  }

  // The actor's policy, and the weights'.
  static policy::PolicyConfig SmallPolicy() { return law::testing::SmallDatasetPolicy(); }
  static config::TrainConfig Config() {
    config::TrainConfig c;
    c.policy = SmallPolicy();
    c.dataset_dir = *dir_;
    c.split = "train";
    c.envs = 2;
    c.threads = 1;
    c.max_steps = 30;         // short episodes: the test is about the protocol
    c.resend_seconds = 1000;  // nothing is resent on a timer here: only to a new learner
    return c;
  }
  static Weights MakeWeights(uint64_t version, uint64_t seed) {
    const policy::PolicyConfig c = SmallPolicy();
    auto p = std::move(policy::Policy::Create(c, seed)).value();
    Weights w;
    w.version = version;
    w.state = p->ExportWeights();
    w.crc = core::Crc32(w.state);
    return w;
  }
  static Control MakeControl(uint64_t incarnation, int iteration, wire::Command phase, uint64_t policy_version) {
    Control c;
    c.run_id = 0x77;
    c.incarnation = incarnation;
    c.iteration = iteration;
    c.iterations = 4;
    c.beta = 1.0;
    c.supervision = "law-pano";
    c.phase = phase;
    c.policy_version = policy_version;
    return c;
  }
  static AckState Ack(uint64_t incarnation, uint64_t watermark, std::set<uint64_t> above = {}) {
    AckState a;
    a.incarnation = incarnation;
    a.durable.watermark = watermark;
    for (uint64_t s : above) a.durable.Add(s);
    return a;
  }
  static eval::SplitWorlds Split() { return std::move(eval::OpenSplit(*dir_, "train")).value(); }

  static std::string* dir_;
  static core::Status* setup_;
};
std::string* ActorServiceTest::dir_ = nullptr;
core::Status* ActorServiceTest::setup_ = nullptr;

bool LastStateIs(const FakeLearner& f, ActorState s) {
  auto r = f.last_report();
  return r && r->report.state == s;
}
std::set<uint64_t> Seqs(const std::vector<FakeLearner::Written>& w) {
  std::set<uint64_t> s;
  for (const auto& x : w) s.insert(x.seq);
  return s;
}

TEST_F(ActorServiceTest, CollectingActorJoinsCollectsPausesFollowsARestartedLearnerAndFlushes) {
  auto owned = std::make_unique<FakeLearner>();
  FakeLearner& learner = *owned;
  ActorOptions opt;
  opt.actor_id = 3;
  CollectingActor actor(Config(), opt, std::move(owned), Split(), core::Logger("actor-test"));
  auto run = std::async(std::launch::async, [&] { return actor.Run(); });

  // No learner yet: it says so, and waits.
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return LastStateIs(f, ActorState::kWaitLearner); }));
  // A learner: control first, then weights, then the ack that says where to start.
  learner.SendControl(MakeControl(11, 0, wire::Command::kCollect, 1));
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return LastStateIs(f, ActorState::kWaitWeights); }));
  learner.SendWeights(MakeWeights(1, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_TRUE(learner.written().empty()) << "collected before the learner said what it holds";
  learner.SendAck(Ack(11, /*watermark=*/2));  // draws 0 and 1 are durable already (a restarted actor)
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return f.written().size() >= 4; }));
  {
    const auto w = learner.written();
    for (const auto& x : w) {
      EXPECT_EQ(x.run_id, 0x77u);
      EXPECT_GE(x.seq, 2u) << "a durable draw was collected again";
      EXPECT_EQ(x.entry.policy_version, 1u);
      auto rec = store::DecodeTrajectory(x.entry.bytes, "written");
      ASSERT_TRUE(rec.ok()) << rec.status().ToString();
      EXPECT_EQ(rec->actor_id, 3u);
      EXPECT_EQ(rec->seq, x.seq);
      EXPECT_EQ(rec->run_id, 0x77u);
      EXPECT_FALSE(rec->steps.empty());
    }
    EXPECT_EQ(Seqs(w).size(), w.size()) << "a seq was written twice to one learner";
  }

  // Its status says where the time goes: stepping, labelling and recording all took some.
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) {
    for (const auto& r : f.reports())
      if (r.report.state == ActorState::kCollecting && r.report.share_render > 0 && r.report.share_label > 0 &&
          r.report.share_record > 0 && r.report.steps > 0)
        return true;
    return false;
  }));

  // Pause: it finishes its running episodes, then reports paused; acks empty its outbox.
  learner.SendControl(MakeControl(11, 0, wire::Command::kPause, 1));
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return LastStateIs(f, ActorState::kPaused); }));
  const size_t paused_at = learner.written().size();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(learner.written().size(), paused_at) << "wrote while paused";
  const std::set<uint64_t> before = Seqs(learner.written());
  const uint64_t unacked = *before.rbegin();  // the newest stays unacked
  std::set<uint64_t> acked(before.begin(), std::prev(before.end()));
  learner.SendAck(Ack(11, 2, acked));
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) {
    auto r = f.last_report();
    return r && r->report.state == ActorState::kPaused && r->outbox == 1;
  })) << "the acked trajectories are still in the outbox";

  // The learner restarts (a new incarnation) and starts iteration 1: what it has
  // not acked is sent to it at once, and collection goes on from the next draw.
  learner.SendControl(MakeControl(12, 1, wire::Command::kCollect, 1));
  learner.SendAck(Ack(12, 2, acked));
  ASSERT_TRUE(learner.WaitUntil([&](const FakeLearner& f) {
    const auto w = f.written();
    return std::any_of(w.begin(), w.end(), [&](const auto& x) { return x.seq == unacked && x.sent_to == 12; }) &&
           w.size() >= paused_at + 3;
  })) << "the unacked trajectory was not resent to the restarted learner";
  for (const auto& x : learner.written()) {
    if (x.sent_to == 12 && x.seq != unacked) {
      EXPECT_GT(x.seq, unacked) << "iteration 1 reused a draw";
    }
  }

  // Stop: running episodes finish and are sent; it returns once all are acked.
  learner.SendControl(MakeControl(12, 1, wire::Command::kStop, 1));
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return LastStateIs(f, ActorState::kFlushing); }, 30));
  ASSERT_EQ(run.wait_for(std::chrono::milliseconds(500)), std::future_status::timeout)
      << "returned before its trajectories were acked";
  // Ack everything it wrote, until it is done (the last episodes may still be arriving).
  ASSERT_TRUE(learner.WaitUntil(
      [&](const FakeLearner& f) {
        learner.SendAck(Ack(12, 0, Seqs(f.written())));
        return run.wait_for(std::chrono::milliseconds(50)) == std::future_status::ready;
      },
      60));
  EXPECT_TRUE(run.get().ok());
  auto last = learner.last_report();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->report.state, ActorState::kStopped);
  EXPECT_EQ(last->outbox, 0u);
}

TEST_F(ActorServiceTest, EvaluationActorPublishesOneResultPerWeightsVersion) {
  auto owned = std::make_unique<FakeLearner>();
  FakeLearner& learner = *owned;
  ActorOptions opt;
  opt.actor_id = 100;
  opt.eval_split = "train";
  opt.eval_episodes = 2;
  EvaluationActor actor(Config(), opt, std::move(owned), Split(), core::Logger("eval-test"));
  auto run = std::async(std::launch::async, [&] { return actor.Run(); });

  learner.SendControl(MakeControl(11, 0, wire::Command::kCollect, 1));
  learner.SendWeights(MakeWeights(1, 5));
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return f.evals().size() == 1; }));
  learner.SendWeights(MakeWeights(2, 6));
  ASSERT_TRUE(learner.WaitUntil([](const FakeLearner& f) { return f.evals().size() == 2; }));
  learner.SendControl(MakeControl(11, 1, wire::Command::kStop, 2));
  ASSERT_EQ(run.wait_for(std::chrono::seconds(60)), std::future_status::ready);
  EXPECT_TRUE(run.get().ok());
  const auto e = learner.evals();
  ASSERT_EQ(e.size(), 2u) << "a version was evaluated twice, or one after the stop";
  for (size_t i = 0; i < e.size(); ++i) {
    EXPECT_EQ(e[i].policy_version, i + 1);
    EXPECT_EQ(e[i].run_id, 0x77u);
    EXPECT_EQ(e[i].split, "train");
    EXPECT_EQ(e[i].means.episodes, 2u);  // the split's first eval_episodes
    EXPECT_GE(e[i].means.success, 0.0);
    EXPECT_LE(e[i].means.success, 1.0);
    EXPECT_GE(e[i].means.ndtw, 0.0);
    EXPECT_LE(e[i].means.ndtw, 1.0);
  }
  EXPECT_EQ(learner.last_report()->report.state, ActorState::kStopped);
}

}  // namespace
}  // namespace law::actor
