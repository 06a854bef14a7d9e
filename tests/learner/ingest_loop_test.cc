// The learner's ingest thread against in-memory actors (fake_actors.h): a
// joining actor is told where it stands, trajectories are stored once and
// acked, a sample from a writer that does not speak for its actor is not,
// evaluations are logged once per version, async mode pauses once the next
// iteration's episodes are in, and a restarted learner acks every actor the
// store knows before it reads anything.
#include "learner/ingest_loop.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "common/wire/dds.h"
#include "common/wire/protocol.h"
#include "learner/publisher.h"
#include "tests/learner/fake_actors.h"
#include "tests/learner/records.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;
using testing::FakeActors;

class IngestLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("law_ingest_loop_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    auto rd = RunDir::Open(dir_, /*resume=*/false);
    ASSERT_TRUE(rd.ok()) << rd.status().ToString();
    rd_ = std::make_unique<RunDir>(std::move(*rd));
    episodes_["ep1"] = "house1";
  }
  void TearDown() override {
    loop_.reset();
    store_.reset();
    fs::remove_all(dir_);
  }
  // Opens the run's store (with the keys it holds) and starts a loop over `actors`.
  FakeActors* Start(config::TrainConfig cfg = {}) {
    std::vector<store::TrajectoryKey> keys;
    loop_.reset();
    store_.reset();
    store_ = std::make_unique<store::TrajectoryStore>(
        std::move(store::TrajectoryStore::Open(rd_->store_path(), &keys)).value());
    wire::TrajectoryContext c;
    c.run_id = rd_->run_id();
    c.max_record_bytes = 1 << 20;
    c.record = {10, 50, 4, 4};
    c.episodes = &episodes_;
    auto ingest =
        std::make_unique<Ingestor>(*store_, keys, rd_->run_id(), store::Checkpoint{}, c, core::Logger("ingest-test"));
    auto owned = std::make_unique<FakeActors>();
    FakeActors* actors = owned.get();
    auto l = IngestLoop::Start(std::move(owned), *rd_, cfg, *store_, std::move(ingest), [] { return uint64_t{1}; });
    EXPECT_TRUE(l.ok()) << l.status().ToString();
    loop_ = std::move(*l);
    return actors;
  }
  store::TrajectoryRecord Record(uint32_t actor, uint64_t seq) const {
    return law::testing::ContractRecord(actor, seq, rd_->run_id());
  }
  law_wire_ActorStatus Status(uint32_t actor) const {
    law_wire_ActorStatus s{};
    s.actor_id = actor;
    s.wire_version = wire::kWireVersion;
    s.incarnation = 1000 + actor;
    s.run_id = rd_->run_id();
    s.state = wire::ToWire(wire::ActorState::kCollecting);
    return s;
  }
  size_t EvalLines() const {
    std::ifstream f(dir_ + "/eval.jsonl");
    size_t n = 0;
    for (std::string line; std::getline(f, line);) n += !line.empty();
    return n;
  }

  std::string dir_;
  std::unique_ptr<RunDir> rd_;
  wire::EpisodeIndex episodes_;
  std::unique_ptr<store::TrajectoryStore> store_;
  std::unique_ptr<IngestLoop> loop_;
};

TEST_F(IngestLoopTest, AcksJoinsStoresOnceAndHearsOnlyWritersThatSpeakForTheirActor) {
  FakeActors* actors = Start();
  // A new actor is told where it stands (nothing durable yet).
  actors->SendStatus(Status(4));
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return a.AckOf(4).has_value(); }));
  EXPECT_EQ(*actors->AckOf(4), store::DurableSeqs{});
  // A status claiming actor 5 from another actor's writer is not heard.
  actors->SendStatus(Status(5), /*speaks=*/false);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return a.drained(); }));
  EXPECT_FALSE(actors->AckOf(5).has_value());
  EXPECT_EQ(loop_->Locked([](LearnerState& s) { return s.registry.Live(core::SteadyClock::now()).size(); }), 1u);

  // Out of order, then a duplicate: stored once each, acked with the watermark.
  actors->SendTrajectory(Record(4, 1), 4);
  actors->SendTrajectory(Record(4, 0), 4);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) {
    auto d = a.AckOf(4);
    return d && d->watermark == 2;
  }));
  EXPECT_EQ(store_->size(), 2u);
  const size_t acks = actors->acks().size();
  actors->SendTrajectory(Record(4, 0), 4);  // it missed the ack: acked again, not stored again
  ASSERT_TRUE(actors->WaitUntil([&](const FakeActors& a) { return a.acks().size() > acks; }));
  EXPECT_EQ(store_->size(), 2u);
  // Claimed by actor 4, written by actor 7's writer: refused, not acked.
  actors->SendTrajectory(Record(4, 2), 7);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return a.drained(); }));
  EXPECT_EQ(store_->size(), 2u);
  EXPECT_EQ(actors->AckOf(4)->watermark, 2u);
  EXPECT_EQ(loop_->Locked([](LearnerState& s) {
    return std::make_pair(s.ingest->duplicates(), s.ingest->refusals().count(store::Refusal::kIdentity));
  }),
            std::make_pair(uint64_t{1}, uint64_t{1}));

  // An evaluation of version 1: logged once, however often it arrives.
  law_wire_EvalResult e{};
  e.actor_id = 100;
  e.policy_version = 1;
  e.run_id = rd_->run_id();
  e.episodes = 20;
  e.sr = 0.25;
  e.ndtw = 0.5;
  e.tl = 8;
  e.ne = 4;
  actors->SendEval(e, "val_seen");
  actors->SendEval(e, "val_seen");
  actors->SendEval(e, "val_seen", /*speaks=*/false);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return a.drained(); }));
  EXPECT_EQ(EvalLines(), 1u);
  EXPECT_TRUE(actors->controls().empty()) << "sync mode pauses from the schedule, not from the ingest thread";
}

TEST_F(IngestLoopTest, ARestartedLearnerAcksEveryActorTheStoreKnowsFirst) {
  FakeActors* actors = Start();
  actors->SendTrajectory(Record(4, 0), 4);
  actors->SendTrajectory(Record(4, 1), 4);
  actors->SendTrajectory(Record(6, 0), 6);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) {
    auto d4 = a.AckOf(4), d6 = a.AckOf(6);
    return d4 && d4->watermark == 2 && d6 && d6->watermark == 1;
  }));
  FakeActors* after = Start();  // the learner restarts on the same store
  const auto acks = after->acks();
  ASSERT_EQ(acks.size(), 2u) << "an ack per known actor, before any sample";
  EXPECT_EQ(acks[0].actor, 4u);
  EXPECT_EQ(acks[0].durable.watermark, 2u);
  EXPECT_EQ(acks[1].actor, 6u);
  EXPECT_EQ(acks[1].durable.watermark, 1u);
  after->SendTrajectory(Record(4, 1), 4);  // sent again to the new learner: a duplicate
  ASSERT_TRUE(after->WaitUntil([](const FakeActors& a) { return a.drained(); }));
  EXPECT_EQ(store_->size(), 3u);
}

TEST_F(IngestLoopTest, AsyncModePausesOnceTheNextIterationsEpisodesAreIn) {
  config::TrainConfig cfg;
  cfg.mode = config::ServiceMode::kAsync;
  cfg.update_size = 2;
  FakeActors* actors = Start(cfg);
  loop_->Locked([&](LearnerState& s) {
    s.phase = wire::LearnerPhase::kTrain;  // iteration 0 trains on what is stored now (nothing)
    s.iteration = 0;
    s.snapshot = store_->size();
  });
  actors->SendTrajectory(Record(4, 0), 4);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return a.AckOf(4).has_value(); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(actors->controls().empty()) << "paused with 1 of iteration 1's 2 episodes in";
  actors->SendTrajectory(Record(4, 1), 4);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return !a.controls().empty(); }));
  actors->SendTrajectory(Record(4, 2), 4);
  ASSERT_TRUE(actors->WaitUntil([](const FakeActors& a) { return a.drained(); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto c = actors->controls();
  ASSERT_EQ(c.size(), 1u) << "one pause per training phase";
  EXPECT_EQ(c[0].phase, wire::Command::kPause);
  EXPECT_EQ(c[0].iteration, 0);
  EXPECT_EQ(c[0].policy_version, 1u);
}

}  // namespace
}  // namespace law::learner

namespace law::learner {
namespace {

// Each actor's acks go to its own partition, by writers of which at most
// max_ack_writers are kept (the least recently acked goes first and is made
// again at its next ack).
TEST(Publisher, EachActorsAcksGoToItsPartitionByBoundedWriters) {
  setenv("CYCLONEDDS_URI", LAW_DDS_CONFIG, 0);
  auto pp = wire::Participant::Create(42, "publisher_unit");
  ASSERT_TRUE(pp.ok()) << pp.status().ToString();
  auto pub = Publisher::Create(**pp, 0x77, 1, config::TrainConfig{}, core::Logger("test"), /*max_ack_writers=*/2);
  ASSERT_TRUE(pub.ok()) << pub.status().ToString();
  std::map<uint32_t, wire::Reader<law_wire_Ack>> in;
  for (uint32_t a : {1u, 2u, 3u}) {
    auto r = wire::Reader<law_wire_Ack>::Create(**pp, wire::ActorPartition(a));
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    in.emplace(a, *r);
  }
  // What each partition's reader gets, as (actor, watermark), within 5 s.
  auto take = [&](uint32_t partition, size_t want, int tries = 500) {
    std::vector<std::pair<uint32_t, uint64_t>> got;
    for (int i = 0; i < tries && got.size() < want; ++i) {
      auto n = in.at(partition).Take([&](const law_wire_Ack& a) { got.emplace_back(a.actor_id, a.watermark); });
      EXPECT_TRUE(n.ok());
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return got;
  };
  using Got = std::vector<std::pair<uint32_t, uint64_t>>;
  (*pub)->Ack(1, store::DurableSeqs{10, {}});
  (*pub)->Ack(2, store::DurableSeqs{20, {}});
  EXPECT_EQ(take(1, 1), (Got{{1, 10}}));
  EXPECT_EQ(take(2, 1), (Got{{2, 20}}));
  EXPECT_EQ((*pub)->AckWriters(), 2u);
  (*pub)->Ack(2, store::DurableSeqs{21, {}});  // 2 is now the most recent: 1's writer goes for 3's
  (*pub)->Ack(3, store::DurableSeqs{30, {}});
  EXPECT_EQ(take(3, 1), (Got{{3, 30}}));
  EXPECT_EQ(take(2, 1), (Got{{2, 21}}));
  EXPECT_EQ((*pub)->AckWriters(), 2u);
  (*pub)->Ack(1, store::DurableSeqs{11, {}});  // made again
  EXPECT_EQ(take(1, 1), (Got{{1, 11}}));
  EXPECT_EQ((*pub)->AckWriters(), 2u);
  // No partition ever saw another actor's ack.
  for (uint32_t a : {1u, 2u, 3u}) EXPECT_TRUE(take(a, 1, 20).empty()) << a;
}

}  // namespace
}  // namespace law::learner
