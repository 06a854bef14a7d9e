#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_serdata_default.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <tuple>

#include "common/core/fileio.h"
#include "common/wire/dds.h"

namespace law::wire {
namespace {

// Loopback only, as the shipped configuration (set before the first participant).
const bool kConfigured = setenv("CYCLONEDDS_URI", LAW_DDS_CONFIG, 0) == 0;

TEST(Wire, TopicNamesCarryTheRunName) {
  EXPECT_EQ(TopicName("exp_1", Topic::kTrajectories), "law/exp_1/trajectories");
  EXPECT_EQ(TopicName("ab_c", Topic::kWeights), "law/ab_c/weights");
  EXPECT_TRUE(CheckRunName("run_01_b2").ok());
  EXPECT_FALSE(CheckRunName("run-1").ok());
  EXPECT_EQ(RunNameFrom("my-run.2"), "my_run_2");
  EXPECT_TRUE(CheckRunName(RunNameFrom(std::string(80, '-'))).ok());
  auto bad = CheckRunName("my run");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("'my run'"), std::string::npos) << bad.ToString();
  EXPECT_NE(bad.message().find("' '"), std::string::npos) << bad.ToString();
  EXPECT_FALSE(CheckRunName("").ok());
  EXPECT_FALSE(CheckRunName(std::string(65, 'a')).ok());
  EXPECT_FALSE(CheckRunName("a/b").ok());
}

TEST(Wire, QosProfilesAreWhatTheTableSays) {
  struct Want {
    Topic t;
    dds_reliability_kind_t rel;
    dds_durability_kind_t dur;
    dds_history_kind_t hist;
    int32_t depth;
  };
  for (const Want& w :
       {Want{Topic::kTrajectories, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_ALL, -1},
        Want{Topic::kAcks, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST, 1},
        Want{Topic::kWeights, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST, 1},
        Want{Topic::kControl, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST, 1},
        Want{Topic::kActorStatus, DDS_RELIABILITY_BEST_EFFORT, DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 1},
        Want{Topic::kLearnerStatus, DDS_RELIABILITY_BEST_EFFORT, DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 1},
        Want{Topic::kEvalResults, DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST,
             16}}) {
    SCOPED_TRACE(TopicSuffix(w.t));
    QosPtr q = MakeQos(w.t);
    dds_reliability_kind_t rel;
    dds_duration_t block;
    ASSERT_TRUE(dds_qget_reliability(q.get(), &rel, &block));
    EXPECT_EQ(rel, w.rel);
    dds_durability_kind_t dur;
    ASSERT_TRUE(dds_qget_durability(q.get(), &dur));
    EXPECT_EQ(dur, w.dur);
    dds_history_kind_t hist;
    int32_t depth;
    ASSERT_TRUE(dds_qget_history(q.get(), &hist, &depth));
    EXPECT_EQ(hist, w.hist);
    if (w.depth > 0) {
      EXPECT_EQ(depth, w.depth);
    }
    if (w.dur == DDS_DURABILITY_TRANSIENT_LOCAL) {
      // A late joiner is served from the durability service's history: it must match.
      dds_duration_t cleanup;
      dds_history_kind_t shist;
      int32_t sdepth, ms, mi, mspi;
      ASSERT_TRUE(dds_qget_durability_service(q.get(), &cleanup, &shist, &sdepth, &ms, &mi, &mspi));
      EXPECT_EQ(shist, DDS_HISTORY_KEEP_LAST);
      EXPECT_EQ(sdepth, w.depth);
    }
  }
}

// In one process: a keyed topic delivers per key, and a second run name is a
// different topic.
// Every keyed reader bounds its instances (and a trajectory reader its samples).
TEST(Wire, KeyedReadersBoundTheirInstances) {
  auto pp = Participant::Create(42, "wire_unit_limits");
  ASSERT_TRUE(pp.ok()) << pp.status().ToString();
  auto limits = [](dds_entity_t reader) {
    QosPtr q(dds_create_qos());
    EXPECT_EQ(dds_get_qos(reader, q.get()), DDS_RETCODE_OK);
    int32_t samples = 0, instances = 0, per_instance = 0;
    EXPECT_TRUE(dds_qget_resource_limits(q.get(), &samples, &instances, &per_instance));
    return std::tuple<int32_t, int32_t>{samples, instances};
  };
  auto traj = Reader<law_wire_Trajectory>::Create(**pp, kAnyActorPartition);
  auto status = Reader<law_wire_ActorStatus>::Create(**pp, kAnyActorPartition);
  auto evals = Reader<law_wire_EvalResult>::Create(**pp, kAnyActorPartition);
  auto acks = Reader<law_wire_Ack>::Create(**pp, ActorPartition(0));
  ASSERT_TRUE(traj.ok() && status.ok() && evals.ok() && acks.ok());
  EXPECT_EQ(limits(traj->handle()), (std::tuple<int32_t, int32_t>{64, 16384}));
  EXPECT_EQ(std::get<1>(limits(status->handle())), 16384);
  EXPECT_EQ(std::get<1>(limits(evals->handle())), 16384);
  EXPECT_EQ(std::get<1>(limits(acks->handle())), 64);
}

TEST(Wire, SamplesRoundTripAndRunsDoNotMix) {
  auto a = Participant::Create(42, "wire_unit_a");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  auto b = Participant::Create(42, "wire_unit_b");
  ASSERT_TRUE(b.ok());
  auto wa = Writer<law_wire_Ack>::Create(**a);
  auto ra = Reader<law_wire_Ack>::Create(**a);
  auto rb = Reader<law_wire_Ack>::Create(**b);
  ASSERT_TRUE(wa.ok() && ra.ok() && rb.ok());
  std::vector<uint64_t> above = {12, 15};
  law_wire_Ack s{};
  s.actor_id = 3;
  s.run_id = 0xabc;
  s.watermark = 10;
  s.above = {2, 2, above.data(), false};
  ASSERT_TRUE(wa->Write(s).ok());
  s.actor_id = 4;
  s.watermark = 1;
  s.above = {0, 0, nullptr, false};
  ASSERT_TRUE(wa->Write(s).ok());
  auto ws = WaitSet::Create(**a);
  ASSERT_TRUE(ws.ok());
  ASSERT_TRUE(ws->Attach(*ra).ok());
  std::map<uint32_t, std::vector<uint64_t>> got;
  for (int i = 0; i < 50 && got.size() < 2; ++i) {
    ws->Wait(0.1);
    ASSERT_TRUE(ra->Take([&](const law_wire_Ack& x) {
                    std::vector<uint64_t> v = {x.watermark};
                    v.insert(v.end(), x.above._buffer, x.above._buffer + x.above._length);
                    got[x.actor_id] = v;
                  }).ok());
  }
  EXPECT_EQ(got[3], (std::vector<uint64_t>{10, 12, 15}));
  EXPECT_EQ(got[4], (std::vector<uint64_t>{1}));
  int other = 0;
  ASSERT_TRUE(rb->Take([&](const law_wire_Ack&) { ++other; }).ok());
  EXPECT_EQ(other, 0);
  // Wake() ends a wait at once.
  ws->Wake();
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(ws->Wait(10));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

TEST(Wire, ABadRunNameIsRefusedBeforeDds) {
  auto p = Participant::Create(42, "bad name");
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("run name"), std::string::npos);
}

TEST(Wire, ActorOfPartitionsTakesExactlyOneActorPartition) {
  EXPECT_EQ(ActorPartition(7), "actor-7");
  EXPECT_EQ(ActorOfPartitions({"actor-7"}), std::optional<uint32_t>(7));
  EXPECT_EQ(ActorOfPartitions({"actor-4294967295"}), std::optional<uint32_t>(4294967295u));
  for (const auto& bad : std::vector<std::vector<std::string>>{{},
                                                               {""},
                                                               {"actor-"},
                                                               {"actor-*"},
                                                               {"actor-07"},
                                                               {"actor-4294967296"},
                                                               {"actor-1x"},
                                                               {"Actor-1"},
                                                               {"actor-1", "actor-2"}})
    EXPECT_FALSE(ActorOfPartitions(bad).has_value()) << fmt::format("{}", fmt::join(bad, ","));
}

// Actor publications in "actor-<id>" reach a reader of "actor-*" (not one of the
// default partition), which learns each sample's writer and its partition.
TEST(Wire, ActorPartitionsNameTheWriter) {
  auto pp = Participant::Create(42, "wire_unit_partitions");
  ASSERT_TRUE(pp.ok()) << pp.status().ToString();
  auto w3 = Writer<law_wire_ActorStatus>::Create(**pp, ActorPartition(3));
  auto w5 = Writer<law_wire_ActorStatus>::Create(**pp, ActorPartition(5));
  auto any = Reader<law_wire_ActorStatus>::Create(**pp, kAnyActorPartition);
  auto plain = Reader<law_wire_ActorStatus>::Create(**pp);
  ASSERT_TRUE(w3.ok() && w5.ok() && any.ok() && plain.ok());
  EXPECT_NE(w3->name().find("[actor-3]"), std::string::npos) << w3->name();
  for (int i = 0; i < 100 && (w3->Matched() < 1 || w5->Matched() < 1); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(w3->Matched(), 1);  // the "actor-*" reader only
  law_wire_ActorStatus s{};
  s.actor_id = 9;  // written by actor 3's writer: a claim its partition does not back
  ASSERT_TRUE(w3->Write(s).ok());
  s.actor_id = 5;  // (status is keep-last 1 per actor id: another key)
  ASSERT_TRUE(w5->Write(s).ok());
  std::vector<std::pair<uint32_t, std::optional<uint32_t>>> got;  // (claimed, writer's partition's actor)
  std::map<uint32_t, bool> speaks;
  WriterIdentities ids(core::Logger("test"));
  for (int i = 0; i < 100 && got.size() < 2; ++i) {
    ASSERT_TRUE(any->Take([&](const law_wire_ActorStatus& x, const SampleInfo& info) {
                     auto parts = any->WriterPartitions(info.writer);
                     ASSERT_TRUE(parts.ok()) << parts.status().ToString();
                     got.push_back({x.actor_id, ActorOfPartitions(*parts)});
                     speaks[x.actor_id] = ids.Speaks(*any, info.writer, x.actor_id);
                     EXPECT_EQ(ids.ActorOf(*any, info.writer), ActorOfPartitions(*parts));
                     // Arrival is the take: just now, never in the future.
                     EXPECT_LE(info.Arrival(), core::SteadyClock::now());
                     EXPECT_LT(core::SecondsSince(info.Arrival()), 5.0);
                   })
                    .ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::sort(got.begin(), got.end());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], (std::pair<uint32_t, std::optional<uint32_t>>(5, 5)));
  EXPECT_EQ(got[1], (std::pair<uint32_t, std::optional<uint32_t>>(9, 3)));
  EXPECT_TRUE(speaks[5]);
  EXPECT_FALSE(speaks[9]);  // actor 3's writer claiming actor 9
  int in_default = 0;
  ASSERT_TRUE(plain->Take([&](const law_wire_ActorStatus&) { ++in_default; }).ok());
  EXPECT_EQ(in_default, 0);
  EXPECT_EQ(any->WriterPartitions(12345).status().code(), core::StatusCode::kNotFound);
}

// Hand-made CDR: `id` the encapsulation (XCDR1 pads a uint64 to 8, XCDR2
// aligns it to 4), `big` the byte order.
struct HandCdr {
  HandCdr(unsigned id, bool big) : align8(id >= 6 ? 4 : 8), big(big) {
    out = {static_cast<char>(id >> 8), static_cast<char>(id & 0xff), 0, 0};
  }
  HandCdr& Put(uint64_t v, size_t size) {
    const size_t a = std::min(size, align8), body = out.size() - 4;
    out.append((a - body % a) % a, '\0');
    for (size_t i = 0; i < size; ++i) out += static_cast<char>(v >> (8 * (big ? size - 1 - i : i)));
    return *this;
  }
  size_t align8;
  bool big;
  std::string out;
};

std::string TrajectoryCdr(unsigned id, bool big, uint32_t actor, uint64_t run, uint64_t seq, uint64_t version,
                          uint32_t iteration, const std::string& record) {
  HandCdr c(id, big);
  c.Put(actor, 4).Put(run, 8).Put(seq, 8).Put(version, 8).Put(iteration, 4).Put(record.size(), 4);
  return c.out + record;
}

// An Ack (run 0xabc, incarnation 1) in encoding `id`.
std::string AckCdr(unsigned id, bool big, uint32_t actor, uint64_t watermark, const std::vector<uint64_t>& above) {
  HandCdr c(id, big);
  c.Put(actor, 4).Put(0xabc, 8).Put(1, 8).Put(watermark, 8).Put(above.size(), 4);
  for (uint64_t a : above) c.Put(a, 8);
  return c.out;
}

// A serdata of `type` from `bytes` as Cyclone's receive path makes one
// (normalised: nullptr if refused).
ddsi_serdata* Received(const ddsi_sertype* type, const std::string& bytes) {
  ddsrt_iovec_t iov{const_cast<char*>(bytes.data()), static_cast<ddsrt_iov_len_t>(bytes.size())};
  return ddsi_serdata_from_ser_iov(type, SDK_DATA, 1, &iov, bytes.size());
}

// A serdata of `type` that holds exactly `bytes`, never normalised (the
// over-read input would corrupt the heap there): made from a valid XCDR1 Ack
// of the same size, then overwritten in place.
ddsi_serdata* Forged(const ddsi_sertype* type, const std::string& bytes) {
  const size_t body = bytes.size() - 4, n = (body - 40) / 8;
  const std::string valid =
      AckCdr(0x0001, false, 0, 0, std::vector<uint64_t>(n, 0)) + std::string(body - 40 - 8 * n, 0);
  ddsi_serdata* sd = Received(type, valid);
  if (sd == nullptr) return nullptr;
  ddsrt_iovec_t ref{};
  ddsi_serdata* held = ddsi_serdata_to_ser_ref(sd, 0, bytes.size(), &ref);
  std::memcpy(ref.iov_base, bytes.data(), bytes.size());
  ddsi_serdata_to_ser_unref(held, &ref);
  return sd;
}

TEST(Wire, OnlyXcdr1IsDeserialisable) {
  EXPECT_TRUE(CheckDeserialisable(std::string("\x00\x00\x00\x00", 4), "acks").ok());
  EXPECT_TRUE(CheckDeserialisable(std::string("\x00\x01\x00\x00", 4) + "body", "acks").ok());
  for (unsigned id : {2u, 3u, 6u, 7u, 0x0100u, 0xffffu}) {
    const std::string cdr = {static_cast<char>(id >> 8), static_cast<char>(id & 0xff), 0, 0, 1, 2, 3, 4};
    auto st = CheckDeserialisable(cdr, "acks");
    EXPECT_EQ(st.code(), core::StatusCode::kCorruption) << id;
    EXPECT_NE(st.message().find(fmt::format("acks sample: encapsulation {:#06x}", id)), std::string::npos)
        << st.ToString();
  }
  EXPECT_NE(CheckDeserialisable(std::string("\x00\x01", 2), "acks").message().find("2 bytes"), std::string::npos);
}

// Readers receive XCDR1 of either byte order and refuse every other encoding
// before Cyclone normalises it (the receive guard), among them the XCDR2
// big-endian Ack over which Cyclone 0.10.2's normaliser writes past its buffer
// (found by fuzz_ack); what bypasses receipt (a local writer's sample, handed
// to the reader as it is) is refused at the take, before deserialisation.
TEST(Wire, ReadersRefuseOtherEncodingsBeforeCycloneNormalisesThem) {
  auto pp = Participant::Create(42, "wire_unit_encoding");
  ASSERT_TRUE(pp.ok()) << pp.status().ToString();
  auto w = Writer<law_wire_Ack>::Create(**pp);
  auto r = Reader<law_wire_Ack>::Create(**pp);  // guards the receipt
  ASSERT_TRUE(w.ok() && r.ok());
  auto topic = (*pp)->TopicEntity(Topic::kAcks, law_wire_Ack_desc);
  ASSERT_TRUE(topic.ok());
  auto type = TopicType((*pp)->handle(), *topic, nullptr, "acks");
  ASSERT_TRUE(type.ok()) << type.status().ToString();
  auto file = core::ReadFile(LAW_ACK_XCDR2_BE);
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const std::string overread = *file;
  ASSERT_EQ(overread.substr(0, 2), std::string("\x00\x06", 2));

  // On receipt (the functions a peer's DATA goes through).
  for (const std::string& ok : {AckCdr(0x0000, true, 1, 5, {7, 9}), AckCdr(0x0001, false, 1, 5, {7, 9})}) {
    ddsi_serdata* sd = Received(*type, ok);
    ASSERT_NE(sd, nullptr);
    law_wire_Ack a{};
    ASSERT_TRUE(ddsi_serdata_to_sample(sd, &a, nullptr, nullptr));
    EXPECT_EQ(a.watermark, 5u);
    EXPECT_EQ(std::vector<uint64_t>(a.above._buffer, a.above._buffer + a.above._length), (std::vector<uint64_t>{7, 9}));
    dds_sample_free(&a, &law_wire_Ack_desc, DDS_FREE_CONTENTS);
    ddsi_serdata_unref(sd);
  }
  EXPECT_EQ(Received(*type, AckCdr(0x0007, false, 1, 5, {7, 9})), nullptr);
  EXPECT_EQ(Received(*type, overread), nullptr);
  EXPECT_EQ(Received(*type, std::string("\x00\x01", 2)), nullptr);
  // A local writer's samples reach the reader as they are.
  ASSERT_GE(dds_writecdr(w->handle(), Received(*type, AckCdr(0x0001, false, 2, 6, {8}))), 0);
  ASSERT_GE(dds_writecdr(w->handle(), Forged(*type, overread)), 0);
  std::map<uint32_t, std::vector<uint64_t>> got;
  std::vector<std::string> refused;
  for (int i = 0; i < 100 && got.size() + refused.size() < 5; ++i) {
    auto n = r->Take(
        [&](const law_wire_Ack& a) {
          std::vector<uint64_t> v = {a.watermark};
          v.insert(v.end(), a.above._buffer, a.above._buffer + a.above._length);
          got[a.actor_id] = v;
        },
        32, [&](const SampleInfo&, const std::string& why) { refused.push_back(why); });
    ASSERT_TRUE(n.ok()) << n.status().ToString();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(got, (std::map<uint32_t, std::vector<uint64_t>>{{2, {6, 8}}}));
  ASSERT_EQ(refused.size(), 4u) << fmt::format("{}", fmt::join(refused, "; "));
  EXPECT_EQ(std::count_if(refused.begin(), refused.end(),
                          [](const std::string& m) {
                            return m.find("3 sample(s) in an encoding other than XCDR1, dropped on receipt") !=
                                   std::string::npos;
                          }),
            3)
      << fmt::format("{}", fmt::join(refused, "; "));
  EXPECT_EQ(std::count_if(
                refused.begin(), refused.end(),
                [](const std::string& m) { return m.find("encapsulation 0x0006 is not XCDR1") != std::string::npos; }),
            1);
}

// What Cyclone puts on the wire parses to what was written, read in place.
TEST(Wire, TrajectoriesAreTakenInPlace) {
  auto pp = Participant::Create(42, "wire_unit_cdr");
  ASSERT_TRUE(pp.ok()) << pp.status().ToString();
  auto w = Writer<law_wire_Trajectory>::Create(**pp, ActorPartition(4));
  auto r = Reader<law_wire_Trajectory>::Create(**pp, kAnyActorPartition);
  ASSERT_TRUE(w.ok() && r.ok());
  for (int i = 0; i < 100 && w->Matched() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::vector<std::string> records;
  for (int i = 0; i < 3; ++i) {
    records.push_back(std::string(1000 * (i + 1) + i, static_cast<char>('a' + i)));
    law_wire_Trajectory s{};
    s.actor_id = 4;
    s.run_id = 0x1234;
    s.seq = 10 + static_cast<uint64_t>(i);
    s.policy_version = 5;
    s.iteration = 1;
    s.record = BorrowBytes(records.back());
    ASSERT_TRUE(w->Write(s).ok());
  }
  std::vector<std::tuple<uint64_t, std::string, std::optional<uint32_t>>> got;
  for (int i = 0; i < 100 && got.size() < 3; ++i) {
    auto n =
        TakeTrajectories(*r, [&](const std::vector<TrajectoryView>& v, const std::vector<dds_instance_handle_t>& wr,
                                 const std::vector<std::string>& errors) {
          EXPECT_TRUE(errors.empty()) << errors.front();
          ASSERT_EQ(v.size(), wr.size());
          for (size_t k = 0; k < v.size(); ++k) {
            EXPECT_EQ(v[k].actor_id, 4u);
            EXPECT_EQ(v[k].run_id, 0x1234u);
            EXPECT_EQ(v[k].policy_version, 5u);
            EXPECT_EQ(v[k].iteration, 1u);
            got.emplace_back(v[k].seq, std::string(v[k].record), ActorOfPartitions(*r->WriterPartitions(wr[k])));
          }
        });
    ASSERT_TRUE(n.ok()) << n.status().ToString();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(got.size(), 3u);
  // One in XCDR2, dropped on receipt, is among the take's errors (the learner counts it).
  auto topic = (*pp)->TopicEntity(Topic::kTrajectories, law_wire_Trajectory_desc);
  ASSERT_TRUE(topic.ok());
  auto type = TopicType((*pp)->handle(), *topic, nullptr, "trajectories");
  ASSERT_TRUE(type.ok()) << type.status().ToString();
  EXPECT_EQ(Received(*type, TrajectoryCdr(7, false, 4, 0x1234, 13, 5, 1, "r")), nullptr);
  std::vector<std::string> errors;
  auto n = TakeTrajectories(*r, [&](const std::vector<TrajectoryView>&, const std::vector<dds_instance_handle_t>&,
                                    const std::vector<std::string>& e) { errors = e; });
  ASSERT_TRUE(n.ok());
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("1 sample(s) in an encoding other than XCDR1, dropped on receipt"), std::string::npos)
      << errors[0];
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(std::get<0>(got[i]), 10u + i);
    EXPECT_EQ(std::get<1>(got[i]), records[i]);
    EXPECT_EQ(std::get<2>(got[i]), std::optional<uint32_t>(4));
  }
}

}  // namespace
}  // namespace law::wire
