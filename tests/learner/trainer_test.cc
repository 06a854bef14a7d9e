// The trainer and its input pipeline (learner/trainer.cc, learner/prefetch.cc).
#include "learner/trainer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "common/core/process.h"
#include "common/core/rng.h"
#include "common/store/trajectory.h"
#include "common/store/trajectory_store.h"
#include "learner/batch.h"
#include "learner/prefetch.h"
#include "tests/testing/policy_fixtures.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;

class TrainingProcess : public ::testing::Environment {
 public:
  void SetUp() override { core::TuneProcessForPolicy(); }
};
const auto* const kTrainingProcess = ::testing::AddGlobalTestEnvironment(new TrainingProcess);

std::string StorePath(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("law_trainer_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return (d / "trajectories.log").string();
}

// Record i: 2 + i % 4 steps of size x size observations whose values depend on i.
store::TrajectoryRecord Record(int i, int size = 16) {
  store::TrajectoryRecord t;
  t.episode_id = std::to_string(i);
  t.instruction_tokens = {2 + i % 40, 3, 4, 0};
  t.depth_size = t.rgb_size = size;
  t.seq = static_cast<uint64_t>(i);
  const int steps = 2 + i % 4;
  for (int s = 0; s < steps; ++s) {
    store::StepRecord r;
    r.depth.assign(static_cast<size_t>(size) * size, static_cast<uint16_t>(1000 * i + s));
    r.rgb.assign(static_cast<size_t>(size) * size * 3, static_cast<uint8_t>(7 * i + s));
    r.prev_action = s == 0 ? -1 : 1;
    r.oracle_action = s == steps - 1 ? 0 : 1 + (i + s) % 3;
    r.taken_action = r.oracle_action;
    r.progress = static_cast<float>(s) / steps;
    t.steps.push_back(r);
  }
  return t;
}

// A store of `n` records (Record(0..n-1)); `sizes`, if given, gets each frame's byte size.
store::TrajectoryStore MakeStore(const std::string& path, int n, std::vector<size_t>* sizes = nullptr) {
  auto s = store::TrajectoryStore::Open(path);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  for (int i = 0; i < n; ++i) {
    const uint64_t before = s->bytes();
    EXPECT_TRUE(s->Append(store::EncodeTrajectory(Record(i))).ok());
    if (sizes) sizes->push_back(s->bytes() - before);
  }
  return std::move(s).value();
}

void ExpectSameEpisode(const policy::EpisodeData& a, const policy::EpisodeData& b, size_t record) {
  SCOPED_TRACE("record " + std::to_string(record));
  EXPECT_EQ(a.tokens, b.tokens);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.prev_action, b.prev_action);
  EXPECT_EQ(a.oracle_action, b.oracle_action);
  EXPECT_EQ(a.oracle_action_2, b.oracle_action_2);
  EXPECT_EQ(a.progress, b.progress);
}

TEST(BatchPrefetcher, BatchesEqualTheSynchronousPath) {
  auto store = MakeStore(StorePath("equal"), 11);
  const std::vector<size_t> order = {7, 2, 9, 0, 10, 4, 1, 8, 3, 6, 5};
  for (size_t depth : {1, 2, 4}) {
    BatchPrefetcher loader(store, order, 3, depth);
    size_t next = 0;
    for (;;) {
      auto batch = loader.Next();
      ASSERT_TRUE(batch.ok()) << batch.status().ToString();
      if (batch->episodes.empty()) break;
      ASSERT_EQ(batch->records.size(), batch->episodes.size());
      EXPECT_EQ(batch->records.size(), std::min<size_t>(3, order.size() - next));  // 3, 3, 3, 2
      for (size_t k = 0; k < batch->records.size(); ++k, ++next) {
        ASSERT_EQ(batch->records[k], order[next]);
        auto sync = LoadEpisode(store, order[next]);
        ASSERT_TRUE(sync.ok());
        ExpectSameEpisode(batch->episodes[k], *sync, order[next]);
        // And the record's own content, not only agreement of two paths.
        EXPECT_EQ(batch->episodes[k].depth[0], 1000 * order[next]);
      }
    }
    EXPECT_EQ(next, order.size());
    EXPECT_TRUE(loader.Next()->episodes.empty());  // the end repeats
  }
}

TEST(BatchPrefetcher, AFailingRecordEndsTheStreamInOrderWithItsName) {
  const std::string path = StorePath("corrupt");
  std::vector<size_t> sizes;
  auto store = MakeStore(path, 6, &sizes);
  // Flip a byte inside record 3's payload on disk (30 bytes in: past its
  // 24-byte frame header; each append is padded, so not near its end): its CRC
  // no longer matches.
  {
    uint64_t offset = 0;
    for (int i = 0; i < 3; ++i) offset += sizes[i];
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(offset + 30));
    char c = 0;
    f.read(&c, 1);
    c ^= 0x20;
    f.seekp(static_cast<std::streamoff>(offset + 30));
    f.write(&c, 1);
  }
  BatchPrefetcher loader(store, {0, 1, 2, 3, 4, 5}, 2);
  auto first = loader.Next();
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->records, (std::vector<size_t>{0, 1}));
  auto failed = loader.Next();  // records 2 and 3
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(failed.status().message().find("trajectories.log: record 3"), std::string::npos)
      << failed.status().ToString();
  auto again = loader.Next();  // the stream stays stopped on the error
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.status().message(), failed.status().message());

  // A valid frame that is not a trajectory fails in DecodeTrajectory, by name;
  // an index past the store's end fails in Read.
  ASSERT_TRUE(store.Append("not a record").ok());
  BatchPrefetcher undecodable(store, {4, 6}, 1);
  EXPECT_TRUE(undecodable.Next().ok());
  auto bad = undecodable.Next();
  EXPECT_NE(bad.status().message().find("trajectories.log: record 6"), std::string::npos) << bad.status().ToString();
  BatchPrefetcher past_end(store, {40}, 4);
  EXPECT_NE(past_end.Next().status().message().find("record 40 of 7"), std::string::npos);
}

TEST(BatchPrefetcher, DestructionMidStreamJoins) {
  auto store = MakeStore(StorePath("early"), 12);
  std::vector<size_t> order(12);
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Never read from (the thread blocks on a full queue), after one batch, and
  // drained to the end: each destructor must return.
  { BatchPrefetcher loader(store, order, 1, 1); }
  {
    BatchPrefetcher loader(store, order, 2, 2);
    ASSERT_TRUE(loader.Next().ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // let the queue fill
  }
  {
    BatchPrefetcher loader(store, order, 5, 1);
    while (!loader.Next()->episodes.empty()) {
    }
  }
  SUCCEED();  // a hang here is a ctest timeout
}

TrainConfig TinyTraining() {
  TrainConfig c;
  c.policy = testing::TinyPolicy();
  c.seed = 5;
  c.epochs = 2;
  c.batch_size = 2;
  return c;
}

TEST(Trainer, TrainsOnWhatTheSynchronousLoopTrainedOn) {
  // The loop the trainer ran before the prefetcher, written out: the same
  // shuffle, each record read and decoded in the consumer's thread.
  auto store = MakeStore(StorePath("trainer_sync"), 5);
  const TrainConfig cfg = TinyTraining();
  auto a = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  auto b = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  Trainer trainer(*a, cfg);
  auto rep = trainer.TrainIteration(store, 3);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_EQ(rep->batches, 6);  // 2 epochs of 3 batches (2, 2, 1)
  EXPECT_EQ(rep->records, 5u);
  EXPECT_EQ(rep->excluded, 0u);

  b->SetLearningRate(cfg.lr);
  const size_t n = store.size();
  for (int epoch = 0; epoch < cfg.epochs; ++epoch) {
    core::Rng rng(core::DeriveSeed(cfg.seed, "shuffle", {3, static_cast<uint64_t>(epoch)}));
    std::vector<size_t> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = i;
    for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
    for (size_t s = 0; s < n; s += 2) {
      std::vector<policy::EpisodeData> data;
      for (size_t k = s; k < std::min(n, s + 2); ++k) data.push_back(*LoadEpisode(store, order[k]));
      std::vector<const policy::EpisodeData*> ptrs;
      for (const auto& d : data) ptrs.push_back(&d);
      ASSERT_TRUE(b->TrainStep(ptrs, {cfg.inflection_coef, cfg.progress_alpha}).ok());
    }
  }
  EXPECT_TRUE(a->ExportWeights() == b->ExportWeights());
  // A different iteration shuffles differently, so the check above can tell orders apart.
  auto c = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  Trainer other(*c, cfg);
  ASSERT_TRUE(other.TrainIteration(store, 4).ok());
  EXPECT_FALSE(c->ExportWeights() == b->ExportWeights());
}

TEST(Trainer, ExcludedRecordsAreNeitherReadNorTrainedOn) {
  const std::string path = StorePath("trainer_exclude");
  auto store = MakeStore(path, 2);
  ASSERT_TRUE(store.Append("not a record").ok());  // record 2
  ASSERT_TRUE(store.Append(store::EncodeTrajectory(Record(3))).ok());
  const TrainConfig cfg = TinyTraining();
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  Trainer trainer(*p, cfg);
  auto all = trainer.TrainIteration(store, 0);
  ASSERT_FALSE(all.ok());
  EXPECT_NE(all.status().message().find("record 2"), std::string::npos) << all.status().ToString();

  const std::vector<uint8_t> exclude = {0, 0, 1};  // record 3 is past the list: included
  auto rep = trainer.TrainIteration(store, 0, &exclude);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_EQ(rep->records, 3u);
  EXPECT_EQ(rep->excluded, 1u);
  EXPECT_EQ(rep->batches, 4);  // 2 epochs of (2, 1)

  const std::vector<uint8_t> too_long(5, 0);
  EXPECT_EQ(trainer.TrainIteration(store, 0, &too_long).status().code(), core::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace law::learner
