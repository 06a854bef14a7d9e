// The learner's torch-free core without DDS: the ledger, the input contract
// (one test per refusal kind), the refusal log, the ingest step against a real
// store, the actor registry and the status mapping.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/core/fileio.h"
#include "common/core/text.h"
#include "common/wire/contract.h"
#include "common/wire/dds.h"
#include "common/wire/protocol.h"
#include "learner/actor_registry.h"
#include "learner/ingestor.h"
#include "learner/ledger.h"
#include "learner/status.h"
#include "tests/learner/records.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
// The contracts (common/store/record_contract.h, common/wire/contract.h) are
// tested here beside the ingestor that applies them.
using store::CheckRecord;
using store::kMaxIdBytes;
using store::kMaxNameBytes;
using store::kMaxTokens;
using store::kNumRefusals;
using store::RecordContract;
using store::Refusal;
using store::Refused;
using wire::Accepted;
using wire::CheckActorStatus;
using wire::CheckControl;
using wire::CheckEvalResult;
using wire::CheckLearnerStatus;
using wire::CheckSender;
using wire::CheckTrajectory;
using wire::CheckTrajectorySample;
using wire::EpisodeIndex;
using wire::kMaxSeqAhead;
using wire::RefusalLog;
using wire::TrajectoryContext;
using wire::Verdict;

// A logger whose lines a test can read back.
struct CapturedLog {
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(200);
  std::shared_ptr<spdlog::logger> log = std::make_shared<spdlog::logger>("test", sink);
  std::vector<std::string> Lines() const { return sink->last_formatted(); }
  size_t Count(const std::string& needle) const {
    size_t n = 0;
    for (const auto& l : Lines()) n += l.find(needle) != std::string::npos;
    return n;
  }
};

TEST(Ledger, WatermarkRisesOverOutOfOrderArrivals) {
  Ledger l;
  l.Add(3, 1);
  l.Add(3, 2);
  EXPECT_EQ(l.Of(3).watermark, 0u);
  EXPECT_EQ(l.Of(3).above, (std::set<uint64_t>{1, 2}));
  l.Add(3, 0);
  EXPECT_EQ(l.Of(3).watermark, 3u);
  EXPECT_TRUE(l.Of(3).above.empty());
  l.Add(3, 5);
  l.Add(3, 5);  // again: no change
  EXPECT_TRUE(l.Has(3, 2));
  EXPECT_FALSE(l.Has(3, 4));
  EXPECT_TRUE(l.Has(3, 5));
  EXPECT_FALSE(l.Has(4, 0));
  EXPECT_EQ(l.Of(4).watermark, 0u);  // never seen
  EXPECT_EQ(l.Actors(), (std::vector<uint32_t>{3}));
}

TEST(Ledger, RebuiltFromTheStoresKeysOfThisRunOnly) {
  std::vector<store::TrajectoryKey> keys(5);
  keys[0] = {"a", false, 1, 7, 0};
  keys[1] = {"b", false, 1, 7, 2};
  keys[2] = {"c", false, 1, 7, 1};
  keys[3] = {"d", false, 2, 7, 0};
  keys[4] = {"e", false, 1, 8, 9};  // another run
  Ledger l = Ledger::FromKeys(keys, 7);
  EXPECT_EQ(l.Of(1).watermark, 3u);
  EXPECT_EQ(l.Of(2).watermark, 1u);
  EXPECT_FALSE(l.Has(1, 9));
}

// A record that satisfies the contract below.
store::TrajectoryRecord GoodRecord(uint32_t actor = 4, uint64_t seq = 2) {
  return law::testing::ContractRecord(actor, seq, 99);
}

class Contract : public ::testing::Test {
 protected:
  Contract() {
    episodes_["ep1"] = "house1";
    c_.run_id = 99;
    c_.max_record_bytes = 1 << 20;
    c_.learner_version = 2;
    c_.record = {10, 50, 4, 4};  // max_steps 10: at most 11 steps
    c_.episodes = &episodes_;
    c_.split = "data split 'train'";
  }
  // The verdict on `t` sent as a sample claiming (actor, seq) from a writer of `writer_actor`.
  Verdict Check(const store::TrajectoryRecord& t, std::optional<uint32_t> writer_actor = 4) {
    bytes_ = store::EncodeTrajectory(t);
    wire::TrajectoryView v;
    v.actor_id = t.actor_id;
    v.run_id = t.run_id;
    v.seq = t.seq;
    v.policy_version = t.policy_version;
    v.record = bytes_;
    return CheckTrajectorySample(v, writer_actor, c_);
  }
  // The kind and message of a refusal, or fails the test.
  static Refused Refusal(const Verdict& v) {
    if (const auto* r = std::get_if<Refused>(&v)) return *r;
    ADD_FAILURE() << "accepted";
    return {Refusal::kInternal, ""};
  }
  EpisodeIndex episodes_;
  TrajectoryContext c_;
  std::string bytes_;
};

TEST_F(Contract, AGoodRecordIsAcceptedWithItsNumbers) {
  Verdict v = Check(GoodRecord());
  ASSERT_TRUE(std::holds_alternative<Accepted>(v)) << Refusal(v).message;
  EXPECT_EQ(std::get<Accepted>(v).steps, 3u);
  EXPECT_EQ(std::get<Accepted>(v).version, 1u);
  EXPECT_TRUE(std::get<Accepted>(v).success);
}

TEST_F(Contract, IdentityAndRun) {
  auto r = Refusal(Check(GoodRecord(), 5));
  EXPECT_EQ(r.kind, Refusal::kIdentity);
  EXPECT_EQ(r.message, "the sample says actor 4, its writer publishes in partition 'actor-5' (actor 4's is 'actor-4')");
  EXPECT_EQ(Refusal(Check(GoodRecord(), std::nullopt)).kind, Refusal::kIdentity);
  auto t = GoodRecord();
  t.run_id = 98;
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kRun);
  EXPECT_NE(r.message.find("run id 0000000000000062, this run is 0000000000000063"), std::string::npos) << r.message;
}

TEST_F(Contract, MalformedOversizedAndSeq) {
  wire::TrajectoryView v;
  v.actor_id = 4;
  v.run_id = 99;
  v.record = "\xff\xff not a protobuf";
  auto r = Refusal(CheckTrajectorySample(v, 4, c_));
  EXPECT_EQ(r.kind, Refusal::kMalformed);
  EXPECT_NE(r.message.find("not a trajectory record"), std::string::npos) << r.message;
  c_.max_record_bytes = 10;
  r = Refusal(Check(GoodRecord()));
  EXPECT_EQ(r.kind, Refusal::kOversized);
  EXPECT_NE(r.message.find("service.max_record_bytes is 10"), std::string::npos) << r.message;
  c_.max_record_bytes = 1 << 20;
  r = Refusal(Check(GoodRecord(4, kMaxSeqAhead + 5)));
  EXPECT_EQ(r.kind, Refusal::kSeq);
  c_.watermark = 10;
  EXPECT_TRUE(std::holds_alternative<Accepted>(Check(GoodRecord(4, kMaxSeqAhead + 5))));  // 10 + 2^20 > seq
}

TEST_F(Contract, HeaderEpisodeSensorsAndVersion) {
  wire::TrajectoryView v;
  const std::string bytes = store::EncodeTrajectory(GoodRecord());
  v.actor_id = 4;
  v.run_id = 99;
  v.seq = 3;  // the record says 2
  v.policy_version = 1;
  v.record = bytes;
  auto r = Refusal(CheckTrajectorySample(v, 4, c_));
  EXPECT_EQ(r.kind, Refusal::kHeader);
  EXPECT_NE(r.message.find("sample says actor 4 seq 3 version 1, its record actor 4 seq 2 version 1"),
            std::string::npos)
      << r.message;
  auto t = GoodRecord();
  t.scene_id = "house2";
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kEpisode);
  EXPECT_NE(r.message.find("episode 'ep1' in scene 'house2' is not in data split 'train'"), std::string::npos);
  t = GoodRecord();
  for (auto& s : t.steps) {
    s.depth.assign(64, 1);
    s.rgb.assign(192, 1);
  }
  t.depth_size = t.rgb_size = 8;
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kSensors);
  EXPECT_NE(r.message.find("depth 8 rgb 8, the policy takes depth 4 rgb 4"), std::string::npos) << r.message;
  t = GoodRecord();
  t.policy_version = 3;
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kVersion);
  EXPECT_NE(r.message.find("policy version 3, newer than the learner's 2"), std::string::npos);
}

TEST_F(Contract, StepsTokensAndProgress) {
  // The cases a hostile peer sent the learner before the contract was total.
  auto t = GoodRecord();
  t.steps.clear();
  auto r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kSteps);
  EXPECT_NE(r.message.find("0 steps, a record holds 1 to collect.max_steps + 1 = 11"), std::string::npos) << r.message;
  t = GoodRecord();
  while (t.steps.size() < 12) t.steps.push_back(t.steps[0]);
  EXPECT_EQ(Refusal(Check(t)).kind, Refusal::kSteps);
  t.steps.resize(11);
  EXPECT_TRUE(std::holds_alternative<Accepted>(Check(t)));  // max_steps + 1 is fine
  t = GoodRecord();
  t.instruction_tokens[1] = 1073741824;
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kTokens);
  EXPECT_NE(r.message.find("token 1073741824 at position 1 is outside the vocabulary [0, 50)"), std::string::npos);
  t.instruction_tokens[1] = -1;
  EXPECT_EQ(Refusal(Check(t)).kind, Refusal::kTokens);
  t = GoodRecord();
  t.instruction_tokens.assign(kMaxTokens + 1, 3);
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kTokens);
  EXPECT_NE(r.message.find("513 instruction tokens, more than 512"), std::string::npos) << r.message;
  t = GoodRecord();
  t.steps[1].progress = 3e38f;  // finite, and squared by the loss to infinity
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kProgress);
  EXPECT_NE(r.message.find("not within [0, 1]"), std::string::npos) << r.message;
  t.steps[1].progress = -0.25f;
  EXPECT_EQ(Refusal(Check(t)).kind, Refusal::kProgress);
  t.steps[1].progress = NAN;  // the decoder's own check
  EXPECT_EQ(Refusal(Check(t)).kind, Refusal::kNumber);
}

TEST_F(Contract, ActionsImagesTextAndNumbers) {
  auto t = GoodRecord();
  t.steps[1].oracle_action = 7;
  auto r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kAction);
  EXPECT_NE(r.message.find("step 1: action 7"), std::string::npos) << r.message;
  t = GoodRecord();
  t.steps[2].rgb.resize(40);
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kImage);
  EXPECT_NE(r.message.find("rgb 40 bytes (want 48)"), std::string::npos) << r.message;
  // Invalid UTF-8 in a record's string: protobuf (proto3 strings) refuses to
  // parse it at all; the text checks below bound what does parse.
  t = GoodRecord();
  t.episode_id = "ep\xff";
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kMalformed);
  EXPECT_TRUE(core::IsValidUtf8(r.message));
  t = GoodRecord();
  t.episode_id = std::string(kMaxIdBytes + 1, 'e');
  episodes_[t.episode_id] = "house1";
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kText);
  EXPECT_NE(r.message.find("episode id of 257 bytes is longer than 256"), std::string::npos) << r.message;
  t = GoodRecord();
  t.oracle = std::string(65, 'a');
  r = Refusal(Check(t));
  EXPECT_EQ(r.kind, Refusal::kText);
  EXPECT_NE(r.message.find("oracle of 65 bytes is longer than 64"), std::string::npos) << r.message;
  t = GoodRecord();
  t.beta = NAN;
  EXPECT_EQ(Refusal(Check(t)).kind, Refusal::kNumber);
  t = GoodRecord();
  t.distance_to_goal = -1;
  EXPECT_EQ(Refusal(Check(t)).kind, Refusal::kNumber);
  t.distance_to_goal = INFINITY;  // ended where the goal is unreachable: a distance still
  EXPECT_TRUE(std::holds_alternative<Accepted>(Check(t)));
}

law_wire_ActorStatus GoodStatus() {
  law_wire_ActorStatus s{};
  s.actor_id = 4;
  s.wire_version = wire::kWireVersion;
  s.run_id = 99;
  s.state = wire::ToWire(wire::ActorState::kCollecting);
  s.steps_per_s = 120;
  s.share_render = 0.5f;
  s.rss_mb = 300;
  return s;
}

TEST(SampleContract, ActorStatus) {
  EXPECT_FALSE(CheckActorStatus(GoodStatus(), 99));
  auto s = GoodStatus();
  s.run_id = 0;  // an actor without run control yet
  EXPECT_FALSE(CheckActorStatus(s, 99));
  s.wire_version = wire::kWireVersion + 1;
  auto r = CheckActorStatus(s, 99);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kWireVersion);
  EXPECT_EQ(r->message, fmt::format("actor status of wire version {}, this build speaks {}", wire::kWireVersion + 1,
                                    wire::kWireVersion));
  s = GoodStatus();
  s.run_id = 98;
  EXPECT_EQ(CheckActorStatus(s, 99)->kind, Refusal::kRun);
  EXPECT_FALSE(CheckActorStatus(s, 0));  // a monitor that does not know the run
  s = GoodStatus();
  s.state = 7;
  EXPECT_EQ(CheckActorStatus(s, 99)->kind, Refusal::kNumber);
  s = GoodStatus();
  s.steps_per_s = NAN;
  EXPECT_NE(CheckActorStatus(s, 99)->message.find("steps/s nan"), std::string::npos);
  s = GoodStatus();
  s.share_waiting = 1.5f;
  EXPECT_EQ(CheckActorStatus(s, 99)->kind, Refusal::kNumber);
  s = GoodStatus();
  s.rss_mb = INFINITY;
  EXPECT_EQ(CheckActorStatus(s, 99)->kind, Refusal::kNumber);
}

law_wire_EvalResult GoodEval(char* split) {
  law_wire_EvalResult e{};
  e.actor_id = 100;
  e.policy_version = 2;
  e.run_id = 99;
  e.split = split;
  e.episodes = 50;
  e.tl = 9.5;
  e.ne = 6.2;
  e.sr = e.os = e.spl = e.ndtw = e.sdtw = e.wa = 0.25;
  return e;
}

TEST(SampleContract, EvalResult) {
  char val[] = "val_seen", bad[] = "\xffval", empty[] = "";
  EXPECT_FALSE(CheckEvalResult(GoodEval(val), 99, 2));
  EXPECT_FALSE(CheckEvalResult(GoodEval(empty), 99, 2));
  // The sample that killed the learner (nlohmann's type_error 316 in eval.jsonl).
  auto r = CheckEvalResult(GoodEval(bad), 99, 2);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kText);
  EXPECT_NE(r->message.find("split '\\xffval' is not valid UTF-8 (byte 0: 0xff)"), std::string::npos) << r->message;
  auto e = GoodEval(val);
  e.split = nullptr;  // Cyclone gives an empty string, but a null must not crash either
  EXPECT_FALSE(CheckEvalResult(e, 99, 2));
  e = GoodEval(val);
  e.sr = NAN;
  EXPECT_EQ(CheckEvalResult(e, 99, 2)->kind, Refusal::kMetrics);
  e = GoodEval(val);
  e.tl = 1e300;
  r = CheckEvalResult(e, 99, 2);
  EXPECT_EQ(r->kind, Refusal::kMetrics);
  EXPECT_NE(r->message.find("TL 1e+300 is not in [0, 100000]"), std::string::npos) << r->message;
  e = GoodEval(val);
  e.wa = 1.01;
  EXPECT_EQ(CheckEvalResult(e, 99, 2)->kind, Refusal::kMetrics);
  e = GoodEval(val);
  e.episodes = 0;
  EXPECT_EQ(CheckEvalResult(e, 99, 2)->kind, Refusal::kMetrics);
  e = GoodEval(val);
  e.policy_version = 3;
  EXPECT_EQ(CheckEvalResult(e, 99, 2)->kind, Refusal::kVersion);
  e = GoodEval(val);
  e.run_id = 1;
  EXPECT_EQ(CheckEvalResult(e, 99, 2)->kind, Refusal::kRun);
}

TEST(SampleContract, ControlAndLearnerStatus) {
  char sup[] = "law-pano", bad[] = "law\xc3";
  law_wire_Control c{};
  c.wire_version = wire::kWireVersion;
  c.run_id = 5;
  c.beta = 0.5;
  c.supervision = sup;
  c.phase = wire::ToWire(wire::Command::kPause);
  EXPECT_FALSE(CheckControl(c));
  c.wire_version = 0;
  auto r = CheckControl(c);
  EXPECT_EQ(r->kind, Refusal::kWireVersion);
  EXPECT_NE(r->message.find("run control of wire version 0"), std::string::npos);
  c.wire_version = wire::kWireVersion;
  c.phase = 3;
  EXPECT_EQ(CheckControl(c)->kind, Refusal::kNumber);
  c.phase = 0;
  c.beta = 2;
  EXPECT_EQ(CheckControl(c)->kind, Refusal::kNumber);
  c.beta = 1;
  c.supervision = bad;
  EXPECT_EQ(CheckControl(c)->kind, Refusal::kText);
  c.supervision = sup;
  // The run: an actor bound to run 5 refuses run 6's control (a stop from
  // another run); any run while unbound (0); run id 0 is no run's.
  EXPECT_FALSE(CheckControl(c, 5));
  c.run_id = 6;
  r = CheckControl(c, 5);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kRun);
  EXPECT_NE(r->message.find("run id 0000000000000006, this run is 0000000000000005"), std::string::npos) << r->message;
  EXPECT_FALSE(CheckControl(c, 0));
  c.run_id = 0;
  EXPECT_EQ(CheckControl(c, 0)->kind, Refusal::kRun);

  law_wire_LearnerStatus s{};
  s.wire_version = wire::kWireVersion;
  s.beta = 1;
  EXPECT_FALSE(CheckLearnerStatus(s));
  s.loss = NAN;
  EXPECT_EQ(CheckLearnerStatus(s)->kind, Refusal::kNumber);
  s.loss = 0;
  s.phase = 4;
  EXPECT_EQ(CheckLearnerStatus(s)->kind, Refusal::kNumber);
  s.phase = 0;
  s.wire_version = 9;
  EXPECT_EQ(CheckLearnerStatus(s)->kind, Refusal::kWireVersion);
}

TEST(RefusalLog, CountsByKindAndLogsOncePerSenderAndKindInABoundedSet) {
  CapturedLog cap;
  RefusalLog log(cap.log, /*max_logged=*/3);
  log.Refuse(1, {Refusal::kSteps, "0 steps"}, "a trajectory");
  log.Refuse(1, {Refusal::kSteps, "0 steps again"}, "a trajectory");
  log.Refuse(2, {Refusal::kSteps, "0 steps"}, "a trajectory");
  log.Refuse(std::nullopt, {Refusal::kMalformed, "bad\x01 cdr"}, "a trajectory");
  EXPECT_EQ(cap.Count("refused a trajectory from actor 1 (steps): 0 steps"), 1u);
  EXPECT_EQ(cap.Count("from actor 2 (steps)"), 1u);
  EXPECT_EQ(cap.Count("from a sender it does not name (malformed): bad\\x01 cdr"), 1u);
  // Senders choose their ids: past 3 pairs, one line says so, and the oldest
  // pair is forgotten for each new one: every new sender's refusal is logged
  // (none is hidden by the earlier ones), and actor 1's steps again if it recurs.
  for (uint32_t a = 10; a < 100; ++a) log.Refuse(a, {Refusal::kText, "x"}, "a trajectory");
  EXPECT_EQ(cap.Count("the oldest is forgotten"), 1u);
  EXPECT_EQ(cap.Count("(text)"), 90u);
  log.Refuse(99, {Refusal::kText, "x"}, "a trajectory");  // still in the set
  EXPECT_EQ(cap.Count("(text)"), 90u);
  log.Refuse(1, {Refusal::kSteps, "0 steps"}, "a trajectory");
  EXPECT_EQ(cap.Count("refused a trajectory from actor 1 (steps): 0 steps"), 2u);
  EXPECT_EQ(log.count(Refusal::kSteps), 4u);
  EXPECT_EQ(log.count(Refusal::kText), 91u);
  EXPECT_EQ(log.total(), 96u);
}

std::string TempStore(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("law_learner_core_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return (d / "trajectories.log").string();
}

TEST(Ingestor, StoresAcceptedSamplesOnceAndAcksTheirSenders) {
  const std::string path = TempStore("ingest");
  auto store = std::move(store::TrajectoryStore::Open(path)).value();
  EpisodeIndex episodes{{"ep1", "house1"}};
  TrajectoryContext c;
  c.max_record_bytes = 1 << 20;
  c.record = {10, 50, 4, 4};
  c.episodes = &episodes;
  CapturedLog cap;
  store::Checkpoint state;
  Ingestor in(store, {}, 99, state, c, cap.log);
  std::vector<std::string> bytes;
  auto sample = [&](store::TrajectoryRecord t) {
    bytes.push_back(store::EncodeTrajectory(t));
    return wire::TrajectoryView{t.actor_id, t.run_id, t.seq, t.policy_version, 0, {}};
  };
  std::vector<wire::TrajectoryView> batch = {sample(GoodRecord(4, 1)), sample(GoodRecord(4, 0)),
                                             sample(GoodRecord(4, 1)), sample(GoodRecord(6, 0))};
  auto bad = GoodRecord(6, 1);
  bad.steps.clear();
  batch.push_back(sample(bad));
  for (size_t i = 0; i < batch.size(); ++i) batch[i].record = bytes[i];
  auto acks = in.Ingest(batch, {4, 4, 4, 6, 6}, /*learner_version=*/1);
  EXPECT_EQ(acks, (std::set<uint32_t>{4, 6}));
  EXPECT_EQ(store.size(), 3u);     // (4, 1), (4, 0), (6, 0)
  EXPECT_EQ(in.duplicates(), 1u);  // (4, 1) twice in one batch
  EXPECT_EQ(in.refusals().count(Refusal::kSteps), 1u);
  EXPECT_EQ(in.ledger().Of(4).watermark, 2u);
  EXPECT_EQ(in.ledger().Of(6).watermark, 1u);
  EXPECT_EQ(in.lag(), (std::vector<int32_t>{0, 0, 0}));  // version 1 records at learner version 1
  EXPECT_EQ(in.Successes(0, 3), 3u);
  IngestInterval iv = in.TakeInterval();
  EXPECT_EQ(iv.trajectories, 3u);
  EXPECT_EQ(iv.steps, 9u);
  EXPECT_EQ(iv.appends, 1u);  // one fdatasync for the batch
  EXPECT_EQ(in.TakeInterval().trajectories, 0u);
  // Sent again (the actor missed the ack): acked, not stored twice.
  acks = in.Ingest({batch[0]}, {4}, 2);
  EXPECT_EQ(acks, (std::set<uint32_t>{4}));
  EXPECT_EQ(store.size(), 3u);
  EXPECT_EQ(in.duplicates(), 2u);

  // A restarted learner rebuilds the same ledger (and lag) from the store's keys.
  std::vector<store::TrajectoryKey> keys;
  auto reopened = std::move(store::TrajectoryStore::Open(path, &keys)).value();
  state.version_records = {0, 3};  // version 1 published at store size 0, version 2 at 3
  Ingestor again(reopened, keys, 99, state, c, cap.log);
  EXPECT_EQ(again.ledger().Of(4).watermark, 2u);
  EXPECT_EQ(again.lag(), (std::vector<int32_t>{0, 0, 0}));
  EXPECT_EQ(again.Successes(0, 3), 3u);
}

TEST(ActorRegistry, JoinsSilenceAndWhatTheScheduleWaitsFor) {
  CapturedLog cap;
  ActorRegistry reg(cap.log, /*max_actors=*/3);
  const TimePoint t0 = core::SteadyClock::now();
  auto s = GoodStatus();
  s.incarnation = 1;
  EXPECT_EQ(reg.OnStatus(s, t0), ActorRegistry::Seen::kJoined);
  EXPECT_EQ(reg.OnStatus(s, t0 + 1s), ActorRegistry::Seen::kKnown);
  s.incarnation = 2;  // restarted
  EXPECT_EQ(reg.OnStatus(s, t0 + 2s), ActorRegistry::Seen::kJoined);
  EXPECT_EQ(reg.Live(t0 + 2s), (std::vector<uint32_t>{4}));
  EXPECT_FALSE(reg.Drained(0, t0 + 2s));  // collecting
  s.state = wire::ToWire(wire::ActorState::kPaused);
  s.outbox = 2;
  reg.OnStatus(s, t0 + 3s);
  EXPECT_EQ(reg.NotDrained(0, t0 + 3s), (std::vector<uint32_t>{4}));  // still 2 unacked
  s.outbox = 0;
  reg.OnStatus(s, t0 + 4s);
  EXPECT_TRUE(reg.Drained(0, t0 + 4s));
  EXPECT_FALSE(reg.Drained(1, t0 + 4s));  // paused in iteration 0, not 1
  EXPECT_NE(reg.Describe(4).find("actor 4 (paused, 0 unacked)"), std::string::npos) << reg.Describe(4);
  // Older than what was heard: ignored.
  s.state = wire::ToWire(wire::ActorState::kCollecting);
  EXPECT_EQ(reg.OnStatus(s, t0 + 1s), ActorRegistry::Seen::kKnown);
  EXPECT_TRUE(reg.Drained(0, t0 + 4s));
  // Silent after kLivenessSeconds: not waited for, warned once, and back when heard.
  EXPECT_TRUE(reg.Sweep(t0 + 6s).empty());
  EXPECT_EQ(reg.Sweep(t0 + 8s), (std::vector<uint32_t>{4}));
  EXPECT_TRUE(reg.Sweep(t0 + 9s).empty());
  EXPECT_EQ(cap.Count("actor 4 silent"), 1u);
  EXPECT_TRUE(reg.Live(t0 + 8s).empty());
  EXPECT_TRUE(reg.Flushed(t0 + 8s));
  EXPECT_EQ(reg.OnStatus(s, t0 + 10s), ActorRegistry::Seen::kBack);
  s.state = wire::ToWire(wire::ActorState::kStopped);
  reg.OnStatus(s, t0 + 11s);
  EXPECT_TRUE(reg.Flushed(t0 + 11s));        // stopped: done
  EXPECT_TRUE(reg.Sweep(t0 + 30s).empty());  // a stopped actor is never reported silent
  // Evaluation actors: not collecting, but waited for at the end.
  auto e = GoodStatus();
  e.actor_id = 100;
  e.eval_actor = true;
  e.state = wire::ToWire(wire::ActorState::kEvaluating);
  EXPECT_EQ(reg.OnStatus(e, t0 + 11s), ActorRegistry::Seen::kKnown);  // no ack for it
  EXPECT_TRUE(reg.Live(t0 + 11s).empty());
  EXPECT_TRUE(reg.EvaluationPending(3, t0 + 11s));
  reg.OnEvaluation(100, 3);
  EXPECT_TRUE(reg.Evaluated(100, 3));
  EXPECT_FALSE(reg.EvaluationPending(3, t0 + 11s));
  // Ids are chosen by senders: at most max_actors (3). A new one takes the
  // place of the one heard longest ago among those not live (4 stopped).
  auto x = GoodStatus();
  x.actor_id = 7;
  EXPECT_EQ(reg.OnStatus(x, t0 + 12s), ActorRegistry::Seen::kJoined);
  x.actor_id = 8;
  EXPECT_EQ(reg.OnStatus(x, t0 + 12s), ActorRegistry::Seen::kJoined);
  EXPECT_EQ(reg.Describe(4), "actor 4 (never heard)");  // evicted
  EXPECT_EQ(cap.Count("actor 4 (not heard for 1 s) makes room"), 1u);
  // With every one live (100, 7, 8), a new id waits...
  x.actor_id = 9;
  EXPECT_EQ(reg.OnStatus(x, t0 + 12s), ActorRegistry::Seen::kIgnored);
  EXPECT_EQ(cap.Count("is ignored until one goes silent"), 1u);
  // ...until they fall silent: then it is admitted in the place of the oldest
  // (eval actor 100, heard at 11 s; its evaluations go with it).
  EXPECT_EQ(reg.OnStatus(x, t0 + 30s), ActorRegistry::Seen::kJoined);
  EXPECT_EQ(reg.Live(t0 + 30s), (std::vector<uint32_t>{9}));
  EXPECT_FALSE(reg.Evaluated(100, 3));
  EXPECT_EQ(reg.evicted(), 2u);
  // 10,000 ids that each speak once and fall silent: the registry stays at 3
  // and a real actor that comes after them is admitted (and would be acked).
  for (uint32_t id = 1000; id < 11000; ++id) {
    x.actor_id = id;
    reg.OnStatus(x, t0 + 40s + std::chrono::seconds((id - 1000) / 3) * 10);
  }
  EXPECT_EQ(reg.size(), 3u);
  x.actor_id = 5;
  EXPECT_EQ(reg.OnStatus(x, t0 + 40s + 40000s), ActorRegistry::Seen::kJoined);
  EXPECT_EQ(reg.size(), 3u);
  EXPECT_EQ(reg.evicted(), 2u + 10000u + 1u);  // 4 and 100, the flood, and room for 5: each counted
}

// An evaluation actor's logged versions: the last kEvaluatedKept kept, every
// older one counts as evaluated (a redelivered old result is not logged again).
TEST(ActorRegistry, EvaluatedVersionsAreBounded) {
  ActorRegistry reg;
  for (uint64_t v = 1; v <= 200; ++v) reg.OnEvaluation(3, v);
  EXPECT_TRUE(reg.Evaluated(3, 1));    // below the kept ones
  EXPECT_TRUE(reg.Evaluated(3, 150));  // kept
  EXPECT_TRUE(reg.Evaluated(3, 200));
  EXPECT_FALSE(reg.Evaluated(3, 201));
  EXPECT_FALSE(reg.Evaluated(4, 1));  // another actor
}

TEST(Status, OneStructMappedToTheLineAndTheSample) {
  LearnerNumbers n;
  n.iteration = 2;
  n.iterations = 5;
  n.beta = 0.25;
  n.phase = wire::LearnerPhase::kTrain;
  n.policy_version = 2;
  n.stored = 40;
  n.collected = 7;
  n.update_size = 20;
  n.duplicates = 3;
  n.refused[static_cast<size_t>(Refusal::kText)] = 2;
  n.refused[static_cast<size_t>(Refusal::kSteps)] = 1;
  n.loss = 0.5;
  n.actors.push_back({4, 100.0, 0, 0, 1, 2, false});
  IngestInterval iv;
  iv.Add(4, 30, 1000, 1.0);
  iv.Add(4, 10, 500, 3.0);
  iv.appends = 1;
  n.SetIngest(iv, 2.0);
  EXPECT_DOUBLE_EQ(n.ingest_steps_per_s, 20.0);
  EXPECT_DOUBLE_EQ(n.ingest_records_per_append, 2.0);
  EXPECT_DOUBLE_EQ(n.lag_mean, 2.0);
  EXPECT_DOUBLE_EQ(n.actors[0].trajectories_per_s, 1.0);
  auto j = ToJson(n);
  EXPECT_EQ(j["phase"], "train");
  EXPECT_EQ(j["refused"], 3);
  EXPECT_EQ(j["refused_by_kind"]["text"], 2);
  EXPECT_EQ(j["refused_by_kind"]["steps"], 1);
  EXPECT_EQ(j["refused_by_kind"].size(), kNumRefusals);
  EXPECT_EQ(j["actors"]["4"]["steps_per_s"], 100.0);
  EXPECT_EQ(j["lag_max"], 3.0);
  auto s = ToSample(n, 99, 7);
  EXPECT_EQ(s.wire_version, wire::kWireVersion);
  EXPECT_EQ(s.run_id, 99u);
  EXPECT_EQ(s.incarnation, 7u);
  EXPECT_EQ(s.phase, wire::ToWire(wire::LearnerPhase::kTrain));
  EXPECT_EQ(s.refused, 3u);
  EXPECT_EQ(s.collected, 7u);
  EXPECT_DOUBLE_EQ(s.ingest_steps_per_s, 20.0);
  EXPECT_FALSE(CheckLearnerStatus(s));  // what the learner sends passes what top checks
  char split[] = "val_unseen";
  auto e = GoodEval(split);
  auto line = nlohmann::json::parse(EvalLine(e, 1700000000.5));
  EXPECT_EQ(line["split"], "val_unseen");
  EXPECT_EQ(line["sr"], 0.25);
  EXPECT_EQ(line["t"], 1700000000.5);
}

// Weights: the run, the size bound, the config's text, the CRC (in that order).
TEST(SampleContract, Weights) {
  std::string state = "weights bytes";
  char cfg[] = "{}";
  law_wire_Weights w{};
  w.run_id = 5;
  w.version = 3;
  w.policy_config_json = cfg;
  w.state = wire::BorrowBytes(state);
  w.state_crc = core::Crc32(state);
  const wire::WeightsContext ctx{5, 100};
  EXPECT_FALSE(wire::CheckWeights(w, ctx));
  EXPECT_FALSE(wire::CheckWeights(w, {0, 100}));  // not bound yet: any run
  w.run_id = 7;
  EXPECT_EQ(wire::CheckWeights(w, ctx)->kind, Refusal::kRun);
  w.run_id = 5;
  auto r = wire::CheckWeights(w, {5, 12});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kOversized);
  EXPECT_NE(r->message.find("weights 3: 13 bytes, at most 12"), std::string::npos) << r->message;
  w.state_crc ^= 1;
  r = wire::CheckWeights(w, ctx);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kWeights);
  EXPECT_NE(r->message.find("does not match"), std::string::npos) << r->message;
  w.state_crc ^= 1;
  char bad_cfg[] = "{\"x\": \"\xff\"}";
  w.policy_config_json = bad_cfg;
  EXPECT_EQ(wire::CheckWeights(w, ctx)->kind, Refusal::kText);
}

// Acks: never a seq the actor has not sent, a bounded and ordered `above`.
TEST(SampleContract, Acks) {
  std::vector<uint64_t> above = {12, 14};
  law_wire_Ack a{};
  a.actor_id = 0;
  a.run_id = 5;
  a.watermark = 10;
  auto set_above = [&] {
    a.above = {static_cast<uint32_t>(above.size()), static_cast<uint32_t>(above.size()), above.data(), false};
  };
  set_above();
  // Sent seqs below 15: 12 and 14 are; 10 as the watermark is (all below it).
  EXPECT_FALSE(wire::CheckAck(a, {5, 15}));
  a.run_id = 6;
  EXPECT_EQ(wire::CheckAck(a, {5, 15})->kind, Refusal::kRun);
  a.run_id = 5;
  // 14 was not sent when only seqs below 14 were.
  auto r = wire::CheckAck(a, {5, 14});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kAck);
  EXPECT_NE(r->message.find("above[1] = 14, the actor has sent only seqs below 14"), std::string::npos) << r->message;
  // A watermark beyond what was sent (a forged "all of it is durable").
  a.watermark = 1ull << 40;
  above.clear();
  set_above();
  r = wire::CheckAck(a, {5, 15});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kAck);
  EXPECT_NE(r->message.find("watermark 1099511627776, the actor has sent only seqs below 15"), std::string::npos)
      << r->message;
  // A starting actor (nothing sent yet) takes the ack as where it stands, within kMaxStartSeq.
  a.watermark = 1000;
  EXPECT_FALSE(wire::CheckAck(a, {5, 0}));
  a.watermark = wire::kMaxStartSeq;
  EXPECT_EQ(wire::CheckAck(a, {5, 0})->kind, Refusal::kAck);
  // `above`: strictly increasing, above the watermark, at most kMaxSeqAhead entries.
  a.watermark = 10;
  above = {12, 12};
  set_above();
  EXPECT_EQ(wire::CheckAck(a, {5, 15})->kind, Refusal::kAck);
  above = {9};
  set_above();
  EXPECT_EQ(wire::CheckAck(a, {5, 15})->kind, Refusal::kAck);
  above.assign(wire::kMaxSeqAhead + 1, 0);  // refused by its count, before any entry is read
  set_above();
  r = wire::CheckAck(a, {5, 0});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Refusal::kAck);
  EXPECT_NE(r->message.find("1048577 seqs above the watermark"), std::string::npos) << r->message;
}

}  // namespace
}  // namespace law::learner
