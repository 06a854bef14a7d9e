#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <thread>

#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/store/checkpoint.h"
#include "common/store/durable_seqs.h"
#include "common/store/trajectory.h"
#include "common/store/trajectory_store.h"

namespace law::store {
namespace {

namespace fs = std::filesystem;

fs::path Dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("law_store_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Record i's payload: its index, then a length and fill that vary with i, so a
// reader that got another record's bytes, or a partial one, sees a mismatch.
std::string Payload(int i) { return std::to_string(i) + ":" + std::string(100 + (i * 37) % 3000, 'a' + i % 26); }

TrajectoryRecord Sample(int steps) {
  TrajectoryRecord t;
  t.episode_id = "42";
  t.scene_id = "procedural/house_1/house_1.glb";
  t.instruction_tokens = {5, 6, 7, 0};
  t.depth_size = 4;
  t.rgb_size = 2;
  for (int s = 0; s < steps; ++s) {
    StepRecord r;
    for (int i = 0; i < 16; ++i) r.depth.push_back(static_cast<uint16_t>(1000 * s + i));
    for (int i = 0; i < 12; ++i) r.rgb.push_back(static_cast<uint8_t>(s * 12 + i));
    r.prev_action = s == 0 ? -1 : 1;
    r.oracle_action = s == steps - 1 ? 0 : 1;
    r.taken_action = r.oracle_action;
    r.oracle_action_2 = 2;
    r.pose.position = {0.25f * s, 0.2f, -1.0f};
    r.progress = static_cast<float>(s) / steps;
    t.steps.push_back(r);
  }
  t.stopped = t.success = true;
  t.distance_to_goal = 0.4f;
  t.policy_version = 3;
  t.beta = 0.75f;
  t.actor_id = 2;
  t.run_id = 9;
  t.seq = 17;
  t.oracle = "law-pano";
  t.dagger_iteration = 1;
  return t;
}

TEST(DurableSeqs, TheWatermarkMovesOverWhatFollowsIt) {
  DurableSeqs d;
  d.Add(2);
  d.Add(1);
  EXPECT_EQ(d.watermark, 0u);
  EXPECT_EQ(d.above, (std::set<uint64_t>{1, 2}));
  EXPECT_FALSE(d.Has(0));
  d.Add(0);
  EXPECT_EQ(d.watermark, 3u);
  EXPECT_TRUE(d.above.empty());
  d.Add(1);  // already durable: no change
  d.Add(7);
  EXPECT_EQ(d, (DurableSeqs{3, {7}}));
  EXPECT_TRUE(d.Has(2));
  EXPECT_FALSE(d.Has(3));
  EXPECT_TRUE(d.Has(7));
}

TEST(DurableSeqs, AnAcksListIsReadIntoTheSameForm) {
  // Out of order, a duplicate, one below the watermark, and the watermark
  // itself (which moves it on): the form Add keeps.
  const uint64_t above[] = {9, 5, 2, 9, 6};
  EXPECT_EQ(DurableSeqs::From(5, above, 5), (DurableSeqs{7, {9}}));
  EXPECT_EQ(DurableSeqs::From(4, nullptr, 0), (DurableSeqs{4, {}}));
}

TEST(Trajectory, RoundTripKeepsEveryField) {
  TrajectoryRecord t = Sample(3);
  auto back = DecodeTrajectory(EncodeTrajectory(t), "test");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->episode_id, "42");
  EXPECT_EQ(back->instruction_tokens, t.instruction_tokens);
  ASSERT_EQ(back->steps.size(), 3u);
  EXPECT_EQ(back->steps[2].depth, t.steps[2].depth);
  EXPECT_EQ(back->steps[1].rgb, t.steps[1].rgb);
  EXPECT_EQ(back->steps[0].prev_action, -1);
  EXPECT_EQ(back->steps[2].oracle_action, 0);
  EXPECT_EQ(back->steps[1].oracle_action_2, 2);
  EXPECT_FLOAT_EQ(back->steps[2].pose.position.x(), 0.5f);
  EXPECT_TRUE(back->success);
  EXPECT_EQ(back->seq, 17u);
  EXPECT_FLOAT_EQ(back->beta, 0.75f);
  EXPECT_EQ(back->oracle, "law-pano");
  EXPECT_EQ(QuantizeDepth(1.0f), 65535);
  EXPECT_EQ(QuantizeDepth(-0.5f), 0);
}

TEST(Trajectory, QuantizeDepthRoundsToTheNearestLevelAndClampsTheRest) {
  // The branch-free form against std::lround over every level and the floats
  // around each rounding boundary (k + 0.5) / 65535.
  for (int k = 0; k < 65535; ++k) {
    const float mid = (static_cast<float>(k) + 0.5f) / 65535.0f;
    for (float d : {static_cast<float>(k) / 65535.0f, std::nextafter(mid, 0.0f), mid, std::nextafter(mid, 2.0f)})
      ASSERT_EQ(QuantizeDepth(d), std::lround(d * 65535.0f)) << "depth " << d << " (level " << k << ")";
  }
  EXPECT_EQ(QuantizeDepth(1.5f), 65535);
  EXPECT_EQ(QuantizeDepth(std::numeric_limits<float>::infinity()), 65535);
  EXPECT_EQ(QuantizeDepth(-std::numeric_limits<float>::infinity()), 0);
  EXPECT_EQ(QuantizeDepth(std::numeric_limits<float>::quiet_NaN()), 0);
}

TEST(Trajectory, KeyIsReadWithoutTheSteps) {
  TrajectoryRecord t = Sample(4);
  t.dagger_iteration = 3;
  t.seq = (3ull << 32) | 5;
  t.run_id = 0xfedcba9876543210ull;
  auto k = DecodeTrajectoryKey(EncodeTrajectory(t), "x");
  ASSERT_TRUE(k.ok()) << k.status().ToString();
  EXPECT_EQ(k->episode_id, "42");
  EXPECT_EQ(k->actor_id, 2u);
  EXPECT_EQ(k->run_id, 0xfedcba9876543210ull);
  EXPECT_EQ(k->seq, (3ull << 32) | 5);
  EXPECT_EQ(k->dagger_iteration, 3);
  EXPECT_EQ(k->policy_version, 3u);
  // Truncated bytes are refused, not misread.
  std::string bytes = EncodeTrajectory(t);
  EXPECT_EQ(DecodeTrajectoryKey(bytes.substr(0, bytes.size() - 7), "x").status().code(), core::StatusCode::kCorruption);
}

TEST(Trajectory, MalformedRecordsAreRefusedByName) {
  EXPECT_EQ(DecodeTrajectory("\xff\xff\xff", "x").status().code(), core::StatusCode::kCorruption);
  TrajectoryRecord t = Sample(2);
  t.steps[1].rgb.pop_back();
  auto r = DecodeTrajectory(EncodeTrajectory(t), "x");
  EXPECT_NE(r.status().message().find("step 1"), std::string::npos) << r.status().ToString();
  t = Sample(2);
  t.steps[0].taken_action = 9;
  EXPECT_NE(DecodeTrajectory(EncodeTrajectory(t), "x").status().message().find("action 9"), std::string::npos);
  t = Sample(2);
  t.steps[1].pose.position.y() = NAN;
  EXPECT_NE(DecodeTrajectory(EncodeTrajectory(t), "x").status().message().find("not finite"), std::string::npos);
  // A record without the schema version (or from a newer writer) is refused by name.
  auto other = DecodeTrajectory(std::string("\x0a\x02\x34\x32", 4), "x");  // episode_id "42" only
  EXPECT_NE(other.status().message().find("schema version 0"), std::string::npos) << other.status().ToString();
}

// The learner's check (no image copies) refuses exactly what the full decode
// refuses, with the same message, and agrees on what it accepts.
TEST(Trajectory, ValidateAgreesWithDecode) {
  std::vector<std::string> inputs = {"", "\xff\xff\xff", std::string("\x0a\x02\x34\x32", 4)};
  for (int variant = 0; variant < 6; ++variant) {
    TrajectoryRecord t = Sample(3);
    if (variant == 1) t.steps[1].rgb.pop_back();
    if (variant == 2) t.steps[2].depth.push_back(7);
    if (variant == 3) t.steps[0].taken_action = 9;
    if (variant == 4) t.steps[1].progress = INFINITY;
    if (variant == 5) t.rgb_size = 0;
    inputs.push_back(EncodeTrajectory(t));
  }
  const std::string good = EncodeTrajectory(Sample(2));
  for (size_t n = 0; n < good.size(); ++n) inputs.push_back(good.substr(0, n));  // every truncation
  inputs.push_back(good);
  int accepted = 0;
  for (const auto& in : inputs) {
    auto d = DecodeTrajectory(in, "x");
    auto v = ValidateTrajectory(in, "x");
    ASSERT_EQ(d.ok(), v.ok()) << in.size() << " bytes: " << d.status().ToString() << " / " << v.status().ToString();
    if (!d.ok()) {
      EXPECT_EQ(d.status().ToString(), v.status().ToString());
      continue;
    }
    ++accepted;
    EXPECT_EQ(v->steps, d->steps.size());
    EXPECT_TRUE(v->header.steps.empty());
    EXPECT_EQ(v->header.seq, d->seq);
    EXPECT_EQ(v->header.episode_id, d->episode_id);
  }
  EXPECT_EQ(accepted, 2);  // Sample(3) unchanged, and the whole of `good`: no truncation passes
}

// Protobuf's wire rules hold: two records back to back are one merged record
// (steps of both, in order; the later scalars win), wherever the steps are.
TEST(Trajectory, ConcatenatedRecordsMergeAsProtobufSays) {
  TrajectoryRecord a = Sample(2), b = Sample(3);
  b.seq = 99;
  b.episode_id = "7";
  b.steps[0].rgb[0] = 200;
  auto m = DecodeTrajectory(EncodeTrajectory(a) + EncodeTrajectory(b), "x");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_EQ(m->steps.size(), 5u);
  EXPECT_EQ(m->steps[1].depth, a.steps[1].depth);
  EXPECT_EQ(m->steps[2].rgb, b.steps[0].rgb);
  EXPECT_EQ(m->seq, 99u);
  EXPECT_EQ(m->episode_id, "7");
  EXPECT_EQ(ValidateTrajectory(EncodeTrajectory(a) + EncodeTrajectory(b), "x")->steps, 5u);
}

// Found by tests/fuzz (trajectory_fuzz's check that the decoders agree): schema_version
// is a uint32, so protobuf reads a longer varint as its low 32 bits (2^32 + 1 as 1) and
// DecodeTrajectory accepted such a record while DecodeTrajectoryKey refused it; stored,
// it made every later open of the store (with keys, as the learner's) fail.
TEST(Trajectory, KeyDecodesWheneverTheRecordDoes) {
  const std::string wide_schema = EncodeTrajectory(Sample(2)) + std::string("\x78\x81\x80\x80\x80\x10", 6);
  ASSERT_TRUE(DecodeTrajectory(wide_schema, "x").ok());
  ASSERT_TRUE(ValidateTrajectory(wide_schema, "x").ok());
  auto k = DecodeTrajectoryKey(wide_schema, "x");
  ASSERT_TRUE(k.ok()) << k.status().ToString();
  EXPECT_EQ(k->seq, 17u);
  const std::string path = (Dir("wide") / "t.log").string();
  {
    auto s = TrajectoryStore::Open(path);
    ASSERT_TRUE(s.ok());
    ASSERT_TRUE(s->Append(wide_schema).ok());
  }
  std::vector<TrajectoryKey> keys;
  auto s = TrajectoryStore::Open(path, &keys);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(keys.size(), 1u);
  // A schema that is not 1 in its low 32 bits is still refused by both.
  const std::string other = EncodeTrajectory(Sample(2)) + std::string("\x78\x82\x80\x80\x80\x10", 6);
  EXPECT_FALSE(DecodeTrajectory(other, "x").ok());
  EXPECT_NE(DecodeTrajectoryKey(other, "x").status().message().find("schema version 2"), std::string::npos);
}

// Every store test runs with direct writes (where the file system takes them)
// and with writes through the page cache: the bytes on disk are the same.
class StoreModes : public ::testing::TestWithParam<bool> {
 protected:
  bool direct() const { return GetParam(); }
};
INSTANTIATE_TEST_SUITE_P(TrajectoryStore, StoreModes, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "direct" : "buffered"; });

void Overwrite(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST_P(StoreModes, AppendReopenAndCutATornTail) {
  std::string path = (Dir(direct() ? "log-d" : "log-b") / "t.log").string();
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_TRUE(s.ok());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(s->Append("record " + std::to_string(i)).ok());
    EXPECT_EQ(s->size(), 3u);
    if (!direct()) {
      EXPECT_FALSE(s->direct_io());
    }
  }
  // Each append ends padded to a 4 KiB block, which is not a torn tail.
  EXPECT_EQ(fs::file_size(path), 3u * 4096);
  EXPECT_EQ(TrajectoryStore::OpenReadOnly(path)->scan().torn_tail_bytes, 0u);
  // A crash mid-append leaves a partial record.
  {
    std::ofstream f(path, std::ios::binary | std::ios::app);
    f << "LAWT partial";
  }
  EXPECT_EQ(TrajectoryStore::OpenReadOnly(path)->scan().torn_tail_bytes, 12u);  // reported, not cut
  EXPECT_EQ(fs::file_size(path), 3u * 4096 + 12);
  auto s = TrajectoryStore::Open(path, nullptr, direct());
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->size(), 3u);
  EXPECT_EQ(s->scan().torn_tail_bytes, 12u);
  EXPECT_EQ(s->scan().damaged_records, 0u);
  EXPECT_EQ(fs::file_size(path), 3u * 4096);
  EXPECT_EQ(*s->Read(1), "record 1");
  ASSERT_TRUE(s->Append("record 3").ok());
  EXPECT_EQ(*s->Read(3), "record 3");
  ASSERT_TRUE(s->TruncateTo(2).ok());
  auto again = TrajectoryStore::Open(path, nullptr, direct());
  EXPECT_EQ(again->size(), 2u);
  EXPECT_EQ(again->scan().torn_tail_bytes, 0u);
  EXPECT_FALSE(again->Read(2).ok());
  // A flipped byte inside the last record, whole on disk (bit rot, not a crash
  // mid-append): damage, reported, counted and kept, not cut as a torn tail.
  std::string bytes = *core::ReadFile(path);
  bytes[4096 + 30] ^= 0x40;
  Overwrite(path, bytes);
  {
    auto damaged = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_TRUE(damaged.ok());
    EXPECT_EQ(damaged->size(), 1u);
    EXPECT_EQ(damaged->scan().torn_tail_bytes, 0u);
    EXPECT_EQ(damaged->scan().damaged_records, 1u);
    EXPECT_EQ(*core::ReadFile(path), bytes);  // nothing cut
    ASSERT_TRUE(damaged->Append("record 4").ok());
  }
  auto after = TrajectoryStore::Open(path, nullptr, direct());
  ASSERT_EQ(after->size(), 2u);
  EXPECT_EQ(after->scan().damaged_records, 1u);
  EXPECT_EQ(*after->Read(1), "record 4");
}

// A batch whose write or fdatasync fails is cut back: it is not counted, and
// no later Open finds its frames beyond the end (they were never acked, and
// would come back as duplicates when the actors send them again).
TEST_P(StoreModes, AFailedWriteOrSyncLeavesNothingBeyondTheEnd) {
  for (const char* point : {"store.write", "store.fdatasync"}) {
    SCOPED_TRACE(point);
    std::string path = (Dir(std::string(direct() ? "fail-d-" : "fail-b-") + point) / "t.log").string();
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_TRUE(s.ok());
    ASSERT_TRUE(s->Append(Payload(0)).ok());
    const uint64_t size = fs::file_size(path);
    core::ArmFailPoint(point, 1);
    auto failed = s->AppendBatch({Payload(1), Payload(2)});
    core::ArmFailPoint("", 0);
    ASSERT_FALSE(failed.ok());
    EXPECT_EQ(failed.code(), core::StatusCode::kIoError);
    EXPECT_EQ(s->size(), 1u);
    EXPECT_EQ(fs::file_size(path), size);     // cut back
    ASSERT_TRUE(s->Append(Payload(3)).ok());  // the store goes on
    auto reopened = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_EQ(reopened->size(), 2u);
    EXPECT_EQ(*reopened->Read(1), Payload(3));
    EXPECT_EQ(reopened->scan().damaged_records, 0u);
  }
}

// A file written before batches were padded (records back to back) reads the
// same, and the first padded append lines up after it.
TEST_P(StoreModes, RecordsWithoutPaddingStillRead) {
  std::string path = (Dir(direct() ? "old-d" : "old-b") / "t.log").string();
  std::string old;
  for (int i = 0; i < 3; ++i) old += core::EncodeFrame(core::FourCC("LAWT"), 1, Payload(i));
  Overwrite(path, old);
  auto s = TrajectoryStore::Open(path, nullptr, direct());
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s->size(), 3u);
  EXPECT_EQ(s->scan().torn_tail_bytes, 0u);
  ASSERT_TRUE(s->AppendBatch({Payload(3), Payload(4)}).ok());
  auto back = TrajectoryStore::Open(path, nullptr, direct());
  ASSERT_EQ(back->size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(*back->Read(i), Payload(i)) << i;
  EXPECT_EQ(fs::file_size(path) % 4096, 0u);
}

// Bit rot: one flipped byte in a record's payload, another in a later record's
// header, a third run of garbage over a whole record. Each damaged record is
// skipped and counted, every other record survives (none is cut), the damage
// stays in the file for whoever wants to look, and appends go on.
TEST_P(StoreModes, DamageInsideTheFileSkipsOnlyTheDamagedRecords) {
  std::string path = (Dir(direct() ? "rot-d" : "rot-b") / "t.log").string();
  constexpr int kRecords = 2000;
  std::vector<uint64_t> offsets;
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_TRUE(s.ok());
    for (int b = 0; b < kRecords / 100; ++b) {
      std::vector<std::string> batch;
      for (int i = 0; i < 100; ++i) batch.push_back(Payload(b * 100 + i));
      std::vector<std::string_view> views(batch.begin(), batch.end());
      ASSERT_TRUE(s->AppendBatch(views).ok());
    }
  }
  // Offsets by a clean scan, to aim the damage.
  std::string bytes = *core::ReadFile(path);
  for (size_t off = 0; offsets.size() < kRecords;) {
    offsets.push_back(off);
    const auto h = core::DecodeFrameHeader(std::string_view(bytes).substr(off), core::FourCC("LAWT"), 1, "t");
    ASSERT_TRUE(h.ok());
    off += core::kFrameHeaderSize + h->length;
    if (offsets.size() % 100 == 0) off = (off + 4095) / 4096 * 4096;
  }
  bytes[offsets[5] + core::kFrameHeaderSize + 3] ^= 0x01;  // record 5's payload
  bytes[offsets[1000] + 9] ^= 0x80;                        // record 1000's length field
  for (size_t i = offsets[1500]; i < offsets[1501]; ++i) bytes[i] = static_cast<char>(0x5a ^ (i & 0xff));
  Overwrite(path, bytes);
  const std::set<int> lost = {5, 1000, 1500};
  auto check = [&](const TrajectoryStore& s, int extra) {
    ASSERT_EQ(s.size(), kRecords - lost.size() + extra);
    EXPECT_EQ(s.scan().damaged_records, 3u);
    EXPECT_EQ(s.scan().torn_tail_bytes, 0u);
    size_t k = 0;
    for (int i = 0; i < kRecords + extra; ++i) {
      if (lost.count(i)) continue;
      ASSERT_EQ(*s.Read(k++), Payload(i)) << "record " << i;
    }
  };
  {
    auto ro = TrajectoryStore::OpenReadOnly(path);
    ASSERT_TRUE(ro.ok());
    check(*ro, 0);
    EXPECT_EQ(ro->scan().damaged_bytes,
              offsets[6] - offsets[5] + offsets[1001] - offsets[1000] + offsets[1501] - offsets[1500]);
  }
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_TRUE(s.ok());
    check(*s, 0);
    EXPECT_EQ(*core::ReadFile(path), bytes);  // nothing cut or rewritten
    ASSERT_TRUE(s->Append(Payload(kRecords)).ok());
  }
  auto s = TrajectoryStore::Open(path, nullptr, direct());
  check(*s, 1);
}

// A torn record (crash mid-append, written out record by record) is cut; the
// records of earlier batches stay.
TEST_P(StoreModes, DamageAtTheTailIsCut) {
  std::string path = (Dir(direct() ? "tail-d" : "tail-b") / "t.log").string();
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(s->Append(Payload(i)).ok());
  }
  std::string bytes = *core::ReadFile(path);
  const std::string torn = core::EncodeFrame(core::FourCC("LAWT"), 1, std::string(10000, 'x')).substr(0, 6000);
  Overwrite(path, bytes + torn);
  auto s = TrajectoryStore::Open(path, nullptr, direct());
  ASSERT_EQ(s->size(), 10u);
  EXPECT_EQ(s->scan().torn_tail_bytes, 6000u);
  EXPECT_EQ(s->scan().damaged_records, 0u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(*s->Read(i), Payload(i));
}

// The store notes beside the log (PATH.acked) the end of what it made durable,
// so damage in records that were acknowledged is never cut as a torn tail:
// a flipped header and a zeroed last byte in the last record (each of which
// alone looks like a crash mid-append) are counted as damage and kept, a real
// torn tail after the noted end is still cut, a log shorter than the noted end
// says acknowledged bytes are gone, and an unreadable note changes nothing.
TEST_P(StoreModes, AcknowledgedRecordsAreNeverCutAsATornTail) {
  const fs::path dir = Dir(direct() ? "acked-d" : "acked-b");
  const std::string path = (dir / "t.log").string();
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(s->Append(Payload(i)).ok());
  }
  ASSERT_TRUE(fs::exists(path + ".acked"));
  const std::string clean = *core::ReadFile(path);
  auto expect_kept = [&](const std::string& bytes, const char* what) {
    Overwrite(path, bytes);
    {
      auto s = TrajectoryStore::Open(path, nullptr, direct());
      ASSERT_TRUE(s.ok()) << what;
      EXPECT_EQ(s->size(), 2u) << what;
      EXPECT_EQ(s->scan().torn_tail_bytes, 0u) << what;
      EXPECT_EQ(s->scan().damaged_records, 1u) << what;
      EXPECT_NE(s->scan().Describe().find("damaged"), std::string::npos) << what;
      EXPECT_EQ(*core::ReadFile(path), bytes) << what << ": nothing cut";
      ASSERT_TRUE(s->Append(Payload(7)).ok());  // after the damage
    }
    auto again = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_EQ(again->size(), 3u) << what;
    EXPECT_EQ(*again->Read(1), Payload(1)) << what;
    EXPECT_EQ(*again->Read(2), Payload(7)) << what;
    EXPECT_EQ(again->scan().damaged_records, 1u) << what;
    Overwrite(path, clean);
  };
  const size_t last = 2 * 4096;  // each batch starts on a block
  std::string header_flip = clean;
  header_flip[last + 5] ^= 0x01;  // inside the frame header: its CRC fails
  expect_kept(header_flip, "a flipped header");
  // Opening the clean log again notes its end (the Append above had moved the note past it).
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_EQ(s->size(), 3u);
  }
  std::string zeroed = clean;
  auto h = core::DecodeFrameHeader(std::string_view(clean).substr(last, core::kFrameHeaderSize), core::FourCC("LAWT"),
                                   1, "test");
  ASSERT_TRUE(h.ok());
  zeroed[last + core::kFrameHeaderSize + h->length - 1] = '\0';  // its last byte zeroed
  expect_kept(zeroed, "a zeroed last byte");
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    ASSERT_EQ(s->size(), 3u);
  }
  // A torn tail after the noted end (a crash mid-append of a batch never acked) is cut.
  Overwrite(path, clean + core::EncodeFrame(core::FourCC("LAWT"), 1, std::string(9000, 'x')).substr(0, 5000));
  {
    auto s = TrajectoryStore::Open(path, nullptr, direct());
    EXPECT_EQ(s->size(), 3u);
    EXPECT_EQ(s->scan().torn_tail_bytes, 5000u);
    EXPECT_EQ(s->scan().damaged_records, 0u);
    EXPECT_EQ(fs::file_size(path), clean.size());
  }
  // A log that ends before the noted end: acknowledged bytes are gone, and said so.
  Overwrite(path, clean.substr(0, 2 * 4096));
  {
    auto s = TrajectoryStore::OpenReadOnly(path);
    EXPECT_EQ(s->size(), 2u);
    EXPECT_EQ(s->scan().lost_acked_bytes, 4096u);
    EXPECT_NE(s->scan().Describe().find("4096 acknowledged bytes beyond the file's end are gone"), std::string::npos)
        << s->scan().Describe();
  }
  // An unreadable note is ignored: the scan is the one without it (the zeroed
  // last byte is a torn tail again, as for a store from before the note).
  Overwrite(path, zeroed);
  Overwrite(path + ".acked", "garbage");
  auto s = TrajectoryStore::Open(path, nullptr, direct());
  EXPECT_EQ(s->size(), 2u);
  EXPECT_EQ(s->scan().damaged_records, 0u);
  EXPECT_GT(s->scan().torn_tail_bytes, 0u);
  // TruncateTo notes the shorter end first: no false damage after it.
  ASSERT_TRUE(s->Append(Payload(8)).ok());
  ASSERT_TRUE(s->TruncateTo(1).ok());
  auto t = TrajectoryStore::Open(path, nullptr, direct());
  EXPECT_EQ(t->size(), 1u);
  EXPECT_EQ(t->scan().damaged_records, 0u);
  EXPECT_EQ(t->scan().torn_tail_bytes, 0u);
}

TEST(TrajectoryStore, OpenHandsBackEveryKeyAndNamesARecordThatHasNone) {
  std::string path = (Dir("keys") / "t.log").string();
  {
    auto s = TrajectoryStore::Open(path);
    ASSERT_TRUE(s.ok());
    for (uint64_t seq : {4, 9}) {
      TrajectoryRecord t = Sample(2);
      t.seq = seq;
      ASSERT_TRUE(s->Append(EncodeTrajectory(t)).ok());
    }
  }
  std::vector<TrajectoryKey> keys;
  ASSERT_TRUE(TrajectoryStore::OpenReadOnly(path, &keys).ok());
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0].seq, 4u);
  EXPECT_EQ(keys[1].seq, 9u);
  EXPECT_EQ(keys[1].actor_id, 2u);
  // A valid frame whose payload is not a trajectory: the scan with keys stops on it by name.
  ASSERT_TRUE(TrajectoryStore::Open(path)->Append("not a record").ok());
  keys.clear();
  auto bad = TrajectoryStore::OpenReadOnly(path, &keys);
  EXPECT_EQ(bad.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(bad.status().message().find("t.log: record 2"), std::string::npos) << bad.status().ToString();
  EXPECT_EQ(TrajectoryStore::OpenReadOnly(path)->size(), 3u);  // without keys the frames are all valid
}

TEST(TrajectoryStore, ReadersSeeEveryRecordWhileOneThreadAppends) {
  std::string path = (Dir("concurrent") / "t.log").string();
  auto s = TrajectoryStore::Open(path);
  ASSERT_TRUE(s.ok());
  constexpr int kRecords = 300;
  std::atomic<bool> writer_done{false};
  core::Status write_status = core::Status::Ok();
  std::thread writer([&] {
    for (int i = 0; i < kRecords && write_status.ok(); ++i) write_status = s->Append(Payload(i));
    writer_done = true;
  });
  // The reader checks the newest visible record in a tight loop (where a record
  // published before it is fully written would show) and every visible record
  // on every 32nd pass and once the writer is done.
  size_t bad = 0, passes = 0;
  std::string first_error;
  auto check = [&](size_t i) {
    auto r = s->Read(i);
    if (r.ok() && *r == Payload(static_cast<int>(i))) return;
    if (first_error.empty()) first_error = r.ok() ? "record " + std::to_string(i) + " differs" : r.status().ToString();
    ++bad;
  };
  for (bool last = false; !last; ++passes) {
    last = writer_done.load();
    const size_t n = s->size();
    const uint64_t published = s->bytes();  // before the file's size: it is on disk by then
    EXPECT_LE(published, std::filesystem::file_size(path));
    if (n > 0) check(n - 1);
    if (last || passes % 32 == 0)
      for (size_t i = 0; i < n; ++i) check(i);
  }
  writer.join();
  ASSERT_TRUE(write_status.ok()) << write_status.ToString();
  EXPECT_EQ(bad, 0u) << first_error;
  EXPECT_EQ(s->size(), static_cast<size_t>(kRecords));
  // ~2,500-4,000 passes on the project's VM; far fewer means the two threads hardly overlapped.
  EXPECT_GT(passes, static_cast<size_t>(kRecords / 10));
}

Checkpoint SampleCheckpoint(uint64_t it) {
  Checkpoint c;
  c.iteration = it;
  c.beta = 0.5;
  c.dataset_episodes = 10 * it;
  c.store_bytes = 1234;
  c.policy_version = it;
  c.policy_config_json = "{}";
  c.train_config_yaml = "seed: 1\n";
  c.seed = 1;
  c.run_id = 0x1234567890abcdefull;
  c.iteration_loss = {1.5, 1.2};
  c.trained_records = 17;
  c.version_records = {9, 17};
  c.model = std::string(1000, 'm') + std::to_string(it);
  c.optimizer = std::string(500, 'o');
  return c;
}

TEST(Checkpoint, RoundTripKeepLastKAndFallBackPastDamage) {
  std::string dir = Dir("ckpt").string();
  for (uint64_t it = 1; it <= 4; ++it) ASSERT_TRUE(SaveCheckpoint(dir, SampleCheckpoint(it), 3).ok());
  EXPECT_FALSE(fs::exists(CheckpointPath(dir, 1)));
  EXPECT_TRUE(fs::exists(CheckpointPath(dir, 2)));
  auto latest = LoadLatestCheckpoint(dir);
  ASSERT_TRUE(latest.ok()) << latest.status().ToString();
  EXPECT_EQ(latest->iteration, 4u);
  EXPECT_EQ(latest->model, SampleCheckpoint(4).model);
  EXPECT_EQ(latest->iteration_loss, (std::vector<double>{1.5, 1.2}));
  EXPECT_EQ(latest->trained_records, 17u);
  EXPECT_EQ(latest->version_records, (std::vector<uint64_t>{9, 17}));
  EXPECT_EQ(latest->run_id, 0x1234567890abcdefull);
  // Damage the newest: one flipped model byte, then a truncation.
  std::string p4 = CheckpointPath(dir, 4);
  std::string bytes = *core::ReadFile(p4);
  std::string flipped = bytes;
  flipped[flipped.size() - 600] ^= 1;
  std::ofstream(p4, std::ios::binary | std::ios::trunc) << flipped;
  auto bad = LoadCheckpoint(p4);
  EXPECT_NE(bad.status().message().find("payload CRC mismatch"), std::string::npos) << bad.status().ToString();
  std::vector<std::string> skipped;
  auto fallback = LoadLatestCheckpoint(dir, &skipped);
  ASSERT_TRUE(fallback.ok());
  EXPECT_EQ(fallback->iteration, 3u);
  EXPECT_EQ(skipped.size(), 1u);
  std::ofstream(p4, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() - 10);
  EXPECT_NE(LoadCheckpoint(p4).status().message().find("truncated"), std::string::npos);
  std::ofstream(p4, std::ios::binary | std::ios::trunc) << "not a checkpoint";
  EXPECT_EQ(LoadCheckpoint(p4).status().code(), core::StatusCode::kCorruption);
  EXPECT_EQ(LoadLatestCheckpoint(Dir("empty").string()).status().code(), core::StatusCode::kNotFound);
}

}  // namespace
}  // namespace law::store
