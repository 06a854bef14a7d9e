// The trainer and its input pipeline (learner/trainer.cc, learner/prefetch.cc).
#include "learner/trainer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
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

// The contract Record() satisfies (TinyPolicy's 16x16 sensors and 50 words).
store::RecordContract Contract() { return {500, 50, 16, 16}; }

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
    BatchPrefetcher loader(store, order, 3, Contract(), depth);
    size_t next = 0;
    for (;;) {
      auto batch = loader.Next();
      ASSERT_TRUE(batch.ok()) << batch.status().ToString();
      if (batch->episodes.empty()) break;
      ASSERT_EQ(batch->records.size(), batch->episodes.size());
      EXPECT_EQ(batch->records.size(), std::min<size_t>(3, order.size() - next));  // 3, 3, 3, 2
      for (size_t k = 0; k < batch->records.size(); ++k, ++next) {
        ASSERT_EQ(batch->records[k], order[next]);
        auto sync = LoadEpisode(store, order[next], Contract());
        ASSERT_TRUE(sync.ok() && sync->has_value());
        ExpectSameEpisode(batch->episodes[k], **sync, order[next]);
        // And the record's own content, not only agreement of two paths.
        EXPECT_EQ(batch->episodes[k].depth[0], 1000 * order[next]);
      }
    }
    EXPECT_EQ(next, order.size());
    EXPECT_TRUE(loader.Next()->episodes.empty());  // the end repeats
  }
}

TEST(BatchPrefetcher, HeldRecordsAreListedNotRead) {
  auto store = MakeStore(StorePath("held"), 6);
  std::vector<uint8_t> held = {0, 1, 0, 1};  // records 1 and 3 (4 and 5 are past the list: read)
  BatchPrefetcher loader(store, {3, 0, 1, 5, 4, 2}, 2, Contract(), 2, held);
  std::vector<std::vector<size_t>> read, kept;
  for (;;) {
    auto batch = loader.Next();
    ASSERT_TRUE(batch.ok()) << batch.status().ToString();
    if (batch->episodes.empty() && batch->held.empty()) break;
    ASSERT_EQ(batch->records.size(), batch->episodes.size());
    for (size_t k = 0; k < batch->records.size(); ++k) EXPECT_EQ(batch->episodes[k].depth[0], 1000 * batch->records[k]);
    read.push_back(batch->records);
    kept.push_back(batch->held);
  }
  EXPECT_EQ(read, (std::vector<std::vector<size_t>>{{0}, {5}, {4, 2}}));
  EXPECT_EQ(kept, (std::vector<std::vector<size_t>>{{3}, {1}, {}}));
}

TEST(BatchPrefetcher, RecordsTrainingCannotUseAreLeftOutByName) {
  const std::string path = StorePath("corrupt");
  std::vector<size_t> sizes;
  auto store = MakeStore(path, 6, &sizes);
  // Flip a byte inside record 3's payload on disk (30 bytes in: past its
  // 24-byte frame header; each append is padded, so not near its end): its CRC
  // no longer matches, after the store was opened (bit rot while it runs).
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
  // A valid frame that is not a trajectory (record 6), and one whose record
  // breaks the contract: no step at all (record 7), and a progress target of
  // 3e38 (record 8), which the loss would square to infinity.
  ASSERT_TRUE(store.Append("not a record").ok());
  store::TrajectoryRecord empty = Record(7);
  empty.steps.clear();
  ASSERT_TRUE(store.Append(store::EncodeTrajectory(empty)).ok());
  store::TrajectoryRecord huge = Record(8);
  huge.steps[1].progress = 3e38f;
  ASSERT_TRUE(store.Append(store::EncodeTrajectory(huge)).ok());

  BatchPrefetcher loader(store, {0, 1, 2, 3, 4, 5, 6, 7, 8}, 2, Contract());
  std::vector<size_t> trained;
  std::map<size_t, std::string> skipped;
  for (;;) {
    auto b = loader.Next();
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    if (b->episodes.empty() && b->skipped.empty()) break;
    trained.insert(trained.end(), b->records.begin(), b->records.end());
    for (const auto& s : b->skipped) skipped[s.index] = s.why;
  }
  EXPECT_EQ(trained, (std::vector<size_t>{0, 1, 2, 4, 5}));
  ASSERT_EQ(skipped.size(), 4u);
  EXPECT_NE(skipped[3].find("trajectories.log: record 3 changed on disk"), std::string::npos) << skipped[3];
  EXPECT_NE(skipped[6].find("trajectories.log: record 6: not a trajectory record"), std::string::npos) << skipped[6];
  EXPECT_NE(skipped[7].find("record 7: 0 steps"), std::string::npos) << skipped[7];
  EXPECT_NE(skipped[8].find("progress targets from 0 to 3e+38"), std::string::npos) << skipped[8];

  // An index past the store's end is not a damaged record: it ends the stream, by name.
  BatchPrefetcher past_end(store, {40}, 4, Contract());
  auto failed = past_end.Next();
  ASSERT_FALSE(failed.ok());
  EXPECT_NE(failed.status().message().find("record 40 of 9"), std::string::npos) << failed.status().ToString();
  EXPECT_EQ(past_end.Next().status().message(), failed.status().message());  // and stays stopped
}

TEST(BatchPrefetcher, DestructionMidStreamJoins) {
  auto store = MakeStore(StorePath("early"), 12);
  std::vector<size_t> order(12);
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Never read from (the thread blocks on a full queue), after one batch, and
  // drained to the end: each destructor must return.
  { BatchPrefetcher loader(store, order, 1, Contract(), 1); }
  {
    BatchPrefetcher loader(store, order, 2, Contract(), 2);
    ASSERT_TRUE(loader.Next().ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // let the queue fill
  }
  {
    BatchPrefetcher loader(store, order, 5, Contract(), 1);
    while (!loader.Next()->episodes.empty()) {
    }
  }
  SUCCEED();  // a hang here is a ctest timeout
}

config::TrainConfig TinyTraining() {
  config::TrainConfig c;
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
  const config::TrainConfig cfg = TinyTraining();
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
  std::vector<double> loss, acc;  // per update, in order
  for (int epoch = 0; epoch < cfg.epochs; ++epoch) {
    core::Rng rng(core::DeriveSeed(cfg.seed, "shuffle", {3, static_cast<uint64_t>(epoch)}));
    std::vector<size_t> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = i;
    for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
    for (size_t s = 0; s < n; s += 2) {
      std::vector<policy::EpisodeData> data;
      for (size_t k = s; k < std::min(n, s + 2); ++k) data.push_back(**LoadEpisode(store, order[k], Contract()));
      std::vector<const policy::EpisodeData*> ptrs;
      for (const auto& d : data) ptrs.push_back(&d);
      auto st = b->TrainStep(ptrs, {cfg.inflection_coef, cfg.progress_alpha});
      ASSERT_TRUE(st.ok());
      loss.push_back(st->loss);
      acc.push_back(st->accuracy);
    }
  }
  EXPECT_TRUE(a->ExportWeights() == b->ExportWeights());
  // The report: means over all 6 updates, and over the last epoch's 3.
  ASSERT_EQ(loss.size(), 6u);
  auto mean = [](const std::vector<double>& v, size_t from) {
    double s = 0;
    for (size_t i = from; i < v.size(); ++i) s += v[i];
    return s / static_cast<double>(v.size() - from);
  };
  EXPECT_DOUBLE_EQ(rep->loss, mean(loss, 0));
  EXPECT_DOUBLE_EQ(rep->accuracy, mean(acc, 0));
  EXPECT_DOUBLE_EQ(rep->last_epoch_loss, mean(loss, 3));
  EXPECT_DOUBLE_EQ(rep->last_epoch_accuracy, mean(acc, 3));
  EXPECT_NE(rep->last_epoch_loss, rep->loss);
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
  const config::TrainConfig cfg = TinyTraining();
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  Trainer trainer(*p, cfg);
  // Record 2 cannot be used: left out (counted once), the iteration goes on.
  auto all = trainer.TrainIteration(store, 0);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  EXPECT_EQ(all->records, 4u);
  EXPECT_EQ(all->skipped_records, 1u);
  EXPECT_EQ(all->batches, 4);  // 2 epochs of (2, 1): record 2's slot in a batch of 2 is empty

  const std::vector<uint8_t> exclude = {0, 0, 1};  // record 3 is past the list: included
  auto rep = trainer.TrainIteration(store, 0, &exclude);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_EQ(rep->records, 3u);
  EXPECT_EQ(rep->excluded, 1u);
  EXPECT_EQ(rep->skipped_records, 0u);
  EXPECT_EQ(rep->batches, 4);  // 2 epochs of (2, 1)

  const std::vector<uint8_t> too_long(5, 0);
  EXPECT_EQ(trainer.TrainIteration(store, 0, &too_long).status().code(), core::StatusCode::kInvalidArgument);
}

TEST(Trainer, ANonFiniteLossMakesNoUpdate) {
  // A record whose progress target is finite but huge passes the decoder's
  // finite check; were it trained on, the loss would square it to infinity and
  // Adam would turn every weight into NaN. The policy skips such a step.
  const config::TrainConfig cfg = TinyTraining();
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  p->SetLearningRate(cfg.lr);
  store::TrajectoryRecord r = Record(1);
  r.steps[0].progress = 3e38f;
  const policy::EpisodeData poisoned = ToEpisodeData(r), good = ToEpisodeData(Record(2));
  const std::string before = p->ExportWeights();
  auto st = p->TrainStep({&poisoned}, {cfg.inflection_coef, cfg.progress_alpha});
  ASSERT_TRUE(st.ok()) << st.status().ToString();
  EXPECT_TRUE(st->skipped);
  EXPECT_FALSE(std::isfinite(st->loss));
  EXPECT_TRUE(p->ExportWeights() == before);  // no update
  EXPECT_TRUE(p->CheckFinite().ok());
  auto ok = p->TrainStep({&good}, {cfg.inflection_coef, cfg.progress_alpha});
  ASSERT_TRUE(ok.ok());
  EXPECT_FALSE(ok->skipped);
  EXPECT_GT(ok->grad_norm, 0);
  EXPECT_FALSE(p->ExportWeights() == before);  // a finite step does update
}

TEST(Trainer, GradientsAreClippedToTheConfiguredNorm) {
  // With clipping at 1e-6 every step moves the weights by Adam's normalised
  // step regardless; what clipping changes is the gradient the moments see,
  // so two policies that differ only in the clip bound end up apart, and the
  // reported norm is the one before clipping (the same for both).
  config::TrainConfig cfg = TinyTraining();
  auto a = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  auto b = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  a->SetLearningRate(cfg.lr);
  b->SetLearningRate(cfg.lr);
  b->SetGradClip(1e-6);
  const policy::EpisodeData d1 = ToEpisodeData(Record(1)), d2 = ToEpisodeData(Record(2));
  auto sa = a->TrainStep({&d1}, {});
  auto sb = b->TrainStep({&d1}, {});
  ASSERT_TRUE(sa.ok() && sb.ok());
  EXPECT_NEAR(sa->grad_norm, sb->grad_norm, 1e-6 * sa->grad_norm);
  EXPECT_GT(sa->grad_norm, 1e-3);
  ASSERT_TRUE(a->TrainStep({&d2}, {}).ok());
  ASSERT_TRUE(b->TrainStep({&d2}, {}).ok());
  EXPECT_FALSE(a->ExportWeights() == b->ExportWeights());
}

TEST(Trainer, FrozenEncodersTrainFromTheFeatureCache) {
  // Records are encoded once, when first trained on, and later passes train
  // from their features: the same losses as reading and encoding every pass.
  auto store = MakeStore(StorePath("trainer_cache"), 9);
  config::TrainConfig cfg = TinyTraining();
  cfg.policy.freeze_encoders = true;
  cfg.epochs = 3;
  config::TrainConfig off = cfg;
  off.feature_cache_mb = 0;
  auto a = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  auto b = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  Trainer cached(*a, cfg), plain(*b, off);
  auto ra = cached.TrainIteration(store, 0);
  auto rb = plain.TrainIteration(store, 0);
  ASSERT_TRUE(ra.ok() && rb.ok()) << ra.status().ToString() << rb.status().ToString();
  EXPECT_EQ(ra->cache_hits, 18u);  // epochs 2 and 3 from the cache
  EXPECT_EQ(ra->cache_records, 9u);
  EXPECT_EQ(rb->cache_hits, 0u);
  EXPECT_EQ(rb->cache_records, 0u);
  EXPECT_EQ(ra->samples, rb->samples);
  EXPECT_NEAR(ra->loss, rb->loss, 1e-5 * rb->loss);
  EXPECT_NEAR(ra->last_epoch_loss, rb->last_epoch_loss, 1e-5 * rb->last_epoch_loss);
  // Per frame (depth + RGB channels) x 16 floats, plus each record's labels.
  const size_t frames = rb->samples / 3,
               feature_bytes = frames * (cfg.policy.depth_channels + cfg.policy.rgb_channels) * 64;
  EXPECT_GT(ra->cache_bytes, feature_bytes);
  EXPECT_LT(ra->cache_bytes, feature_bytes + 9 * 1024);

  // Appended records are read and encoded in the next iteration's first pass only.
  for (int i = 9; i < 12; ++i) ASSERT_TRUE(store.Append(store::EncodeTrajectory(Record(i))).ok());
  auto again = cached.TrainIteration(store, 1);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->cache_hits, 9u + 2 * 12u);
  EXPECT_EQ(again->cache_records, 12u);

  // Other encoder weights make the cache stale: it is rebuilt, not trained on.
  ASSERT_TRUE(a->ImportWeights(std::move(policy::Policy::Create(cfg.policy, 2)).value()->ExportWeights()).ok());
  auto rebuilt = cached.TrainIteration(store, 2);
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
  EXPECT_EQ(rebuilt->cache_hits, 2 * 12u);
  EXPECT_EQ(rebuilt->cache_records, 12u);

  // A budget that holds about 3 records' features keeps only what fits.
  config::TrainConfig small = cfg;
  small.feature_cache_mb = static_cast<double>(ra->cache_bytes) / 3 / 1048576.0;
  auto c = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  Trainer budget(*c, small);
  auto rc = budget.TrainIteration(store, 0);
  ASSERT_TRUE(rc.ok()) << rc.status().ToString();
  EXPECT_LE(rc->cache_bytes, ra->cache_bytes / 3);
  EXPECT_GE(rc->cache_records, 1u);
  EXPECT_LT(rc->cache_records, 6u);
  EXPECT_EQ(rc->cache_hits, 2 * rc->cache_records);
  // Trained encoders: nothing to cache.
  auto d = std::move(policy::Policy::Create(TinyTraining().policy, 1)).value();
  Trainer unfrozen(*d, TinyTraining());
  auto rd = unfrozen.TrainIteration(store, 0);
  ASSERT_TRUE(rd.ok());
  EXPECT_EQ(rd->cache_records, 0u);
  EXPECT_EQ(rd->cache_hits, 0u);
}

TEST(Trainer, AnIterationTrainsAtTheDecayedLearningRate) {
  // lr 1e-3 with decay 0.5 at iteration 2 trains as lr 2.5e-4 without decay.
  auto store = MakeStore(StorePath("trainer_lr"), 4);
  config::TrainConfig decayed = TinyTraining(), constant = TinyTraining();
  decayed.lr = 1e-3;
  decayed.lr_decay = 0.5;
  constant.lr = 2.5e-4;
  auto a = std::move(policy::Policy::Create(decayed.policy, 1)).value();
  auto b = std::move(policy::Policy::Create(constant.policy, 1)).value();
  Trainer ta(*a, decayed), tb(*b, constant);
  EXPECT_DOUBLE_EQ(ta.LearningRate(0), 1e-3);
  auto ra = ta.TrainIteration(store, 2), rb = tb.TrainIteration(store, 2);
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_DOUBLE_EQ(ra->lr, 2.5e-4);
  EXPECT_DOUBLE_EQ(rb->lr, 2.5e-4);
  EXPECT_TRUE(a->ExportWeights() == b->ExportWeights());
  auto c = std::move(policy::Policy::Create(decayed.policy, 1)).value();
  Trainer tc(*c, decayed);
  ASSERT_TRUE(tc.TrainIteration(store, 2, nullptr).ok());
  decayed.lr_decay = 0.6;
  auto d = std::move(policy::Policy::Create(decayed.policy, 1)).value();
  Trainer td(*d, decayed);
  ASSERT_TRUE(td.TrainIteration(store, 2).ok());
  EXPECT_FALSE(c->ExportWeights() == d->ExportWeights());  // another rate, other weights
}

}  // namespace
}  // namespace law::learner
