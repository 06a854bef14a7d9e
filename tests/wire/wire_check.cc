// law-wire-check: a separate DDS participant for the service's tests and
// benchmarks. Modes:
//   publish-weights --bytes N   publish one Weights sample of N bytes (of run
//                               --run-id), then hold it (transient-local) for
//                               --hold seconds
//   read-weights                join late, wait for the current weights, verify
//                               the CRC, print "weights version V bytes N crc C"
//   inject --kind K             publish one malformed trajectory (garbage,
//                               schema, nan, oversized, unknown-episode, run) on the
//                               trajectory topic, as actor --actor-id
//   flood --dataset D --count N publish N valid trajectories (episodes of D's
//                               split, --steps steps of --size RGB-D) with seqs
//                               --first-seq.., as fast as reliable delivery
//                               allows; then wait for the learner's ack of all
//                               of them; prints the send and acked rates
//   bcast --bytes N --count K   wait for --readers matched weights readers,
//                               publish K weights versions --interval s apart,
//                               print "publish V unix T" for each
//   read-weights --count K      as above, and keep reading until K versions;
//                               prints "received version V ... unix T" each
//   fake-actors --count N       join the run as N actors (ids --first-id..),
//                               each one status from a writer in its own
//                               partition (made --batch at a time, matched,
//                               then deleted); prints the rate
//   read-acks --actor-id A      read the acks in actor A's partition for
//                               --timeout s, one line each ("ack for actor I
//                               watermark W"); exit 3 if the reader cannot be
//                               made, 4 if none came
//   forge --what W              a forged learner sample (W: acks, weights,
//                               control): create a writer of the learner's
//                               topic (exit 3 if DDS Security refuses it), wait
//                               --timeout s for a matched reader (exit 4 if
//                               none: a peer DDS Security does not let in), then
//                               write what would harm the run (an ack, in actor
//                               --actor-id's partition, that says its seqs are
//                               all durable; weights
//                               version 999; control "stop") and exit 0
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include "common/core/clock.h"
#include "common/core/fileio.h"
#include "common/core/process.h"
#include "common/core/rng.h"
#include "common/episodes/episode.h"
#include "common/store/trajectory.h"
#include "common/wire/dds.h"

using namespace law;

namespace {

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

int Fail(const core::Status& st) {
  std::fprintf(stderr, "error: %s\n", st.ToString().c_str());
  return 1;
}

store::TrajectoryRecord ValidRecord(uint32_t actor, uint64_t run, uint64_t seq, const std::string& episode) {
  store::TrajectoryRecord r;
  r.episode_id = episode;
  r.scene_id = "scene";
  r.instruction_tokens = {1, 2, 3};
  r.depth_size = 4;
  r.rgb_size = 4;
  for (int t = 0; t < 3; ++t) {
    store::StepRecord s;
    s.depth.assign(16, 100);
    s.rgb.assign(48, 7);
    s.prev_action = t == 0 ? -1 : 1;
    s.oracle_action = t == 2 ? 0 : 1;
    s.taken_action = s.oracle_action;
    r.steps.push_back(s);
  }
  r.actor_id = actor;
  r.run_id = run;
  r.seq = seq;
  r.oracle = "law-pano";
  return r;
}

// A record the learner accepts: a known episode and scene, the policy's sensor
// sizes, finite poses, valid actions, policy version 0.
store::TrajectoryRecord FloodRecord(const episodes::Episode& ep, uint32_t actor, uint64_t run, uint64_t seq, int steps,
                                    int size) {
  store::TrajectoryRecord r;
  r.episode_id = ep.episode_id;
  r.scene_id = ep.scene_id;
  r.instruction_tokens = ep.instruction_tokens;
  if (r.instruction_tokens.empty()) r.instruction_tokens = {1, 2, 3};
  r.depth_size = size;
  r.rgb_size = size;
  core::Rng rng(seq + 1);
  for (int t = 0; t < steps; ++t) {
    store::StepRecord s;
    s.depth.resize(static_cast<size_t>(size) * size);
    s.rgb.resize(static_cast<size_t>(size) * size * 3);
    for (auto& d : s.depth) d = static_cast<uint16_t>(rng.UniformInt(0, 65535));
    for (auto& c : s.rgb) c = static_cast<uint8_t>(rng.UniformInt(0, 255));
    s.prev_action = t == 0 ? -1 : 1;
    s.oracle_action = t == steps - 1 ? 0 : 1;
    s.taken_action = s.oracle_action;
    s.pose.position = {0.25f * t, 0.2f, 0};
    s.progress = static_cast<float>(t) / steps;
    r.steps.push_back(s);
  }
  r.stopped = true;
  r.actor_id = actor;
  r.run_id = run;
  r.seq = seq;
  r.oracle = "law-pano";
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  // Large records: keep freed buffers on the heap (a fresh mmap per 800 KB record
  // made encoding and decoding ~60x slower; core/process.h).
  core::TuneProcessForPolicy();
  CLI::App app{"law-wire-check: a DDS peer for the service's tests"};
  app.require_subcommand(1);
  std::string run = "wirecheck";
  int domain = -1;
  app.add_option("--run", run, "run name (topic prefix)");
  app.add_option("--domain", domain, "DDS domain id (default: the configuration's)");
  auto* pub = app.add_subcommand("publish-weights", "publish one Weights sample and hold it");
  uint64_t bytes = 1 << 20, version = 1;
  double hold = 120;
  pub->add_option("--bytes", bytes, "state size in bytes");
  pub->add_option("--version", version, "weights version");
  pub->add_option("--hold", hold, "seconds to keep the sample available");
  uint64_t run_id = 0;
  auto* read = app.add_subcommand("read-weights", "join late and read the current weights");
  double timeout = 60;
  int count = 1;
  read->add_option("--timeout", timeout, "seconds to wait");
  const auto hex_to_decimal = [](std::string s) { return std::to_string(std::stoull(s, nullptr, 16)); };
  pub->add_option("--run-id", run_id, "run id (hex) the sample claims")->transform(hex_to_decimal);
  auto* inject = app.add_subcommand("inject", "publish one malformed trajectory");
  std::string kind = "garbage", episode = "no-such-episode";
  uint32_t actor = 900;
  uint64_t seq = 0;
  inject->add_option("--kind", kind, "garbage|schema|nan|oversized|unknown-episode|run|valid")->required();
  inject->add_option("--actor-id", actor, "sender actor id");
  inject->add_option("--run-id", run_id, "run id (hex) the record claims")->transform(hex_to_decimal);
  inject->add_option("--seq", seq, "seq the record claims");
  inject->add_option("--episode", episode, "episode id for unknown-episode/valid");
  std::string partition;
  inject->add_option("--partition", partition, "DDS partition to publish in (default: actor-<actor id>)");
  read->add_option("--count", count, "versions to receive (distinct), one line each");
  auto* flood = app.add_subcommand("flood", "publish N valid trajectories as fast as reliable delivery allows");
  std::string dataset, split = "train";
  int steps = 40, size = 64, distinct = 16;
  uint64_t first_seq = 0;
  double ack_timeout = 600;
  bool pre_encode = false;
  flood->add_option("--dataset", dataset, "dataset dir (the learner's dataset.dir)")->required();
  flood->add_option("--split", split, "split (the learner's dataset.split)");
  flood->add_option("--count", count, "records to publish");
  flood->add_option("--steps", steps, "steps per record");
  flood->add_option("--size", size, "depth and RGB size (the policy's)");
  flood->add_option("--actor-id", actor, "sender actor id");
  flood->add_option("--run-id", run_id, "run id (hex, RUN/run.json)")->required()->transform(hex_to_decimal);
  flood->add_option("--first-seq", first_seq, "seq of the first record (then consecutive)");
  flood->add_option("--distinct", distinct, "distinct payloads encoded up front (cycled)");
  flood->add_option("--ack-timeout", ack_timeout, "seconds to wait for the learner's acks (0: do not wait)");
  flood->add_flag("--pre-encode", pre_encode,
                  "encode every record before the clock starts (memory: count x record size), so the sender "
                  "only writes, as ddsperf's publisher does");
  auto* bcast = app.add_subcommand("bcast", "publish K weights versions to R matched readers");
  int readers = 4;
  double interval = 1;
  bcast->add_option("--bytes", bytes, "state size in bytes");
  bcast->add_option("--count", count, "versions to publish (1..K)");
  bcast->add_option("--readers", readers, "matched readers to wait for");
  bcast->add_option("--interval", interval, "seconds between versions");
  bcast->add_option("--hold", hold, "seconds to keep the last sample available");
  auto* forge = app.add_subcommand("forge", "try to publish a forged ack, weights or control sample");
  std::string what;
  forge->add_option("--what", what, "acks|weights|control")
      ->required()
      ->check(CLI::IsMember({"acks", "weights", "control"}));
  forge->add_option("--actor-id", actor, "the actor a forged ack is for");
  forge->add_option("--run-id", run_id, "run id (hex) the sample claims")->transform(hex_to_decimal);
  forge->add_option("--timeout", timeout, "seconds to wait for a matched reader");
  auto* read_acks = app.add_subcommand("read-acks", "read the acks in actor --actor-id's partition");
  read_acks->add_option("--actor-id", actor, "whose partition to read")->required();
  read_acks->add_option("--timeout", timeout, "seconds to read");
  auto* fakes = app.add_subcommand("fake-actors", "join the run as --count actors that each send one status");
  uint32_t first_id = 1000;
  int batch = 200;
  fakes->add_option("--first-id", first_id, "the first fake actor id (then consecutive)");
  fakes->add_option("--count", count, "fake actors");
  fakes->add_option("--batch", batch, "writers made (and matched) at a time");
  fakes->add_option("--run-id", run_id, "run id (hex) the statuses claim")->transform(hex_to_decimal);
  CLI11_PARSE(app, argc, argv);

  auto pp = wire::Participant::Create(domain, run);
  if (!pp.ok()) return Fail(pp.status());

  if (*forge) {
    // Each kind: create the writer, wait for a reader, write the forgery.
    auto attempt = [&](auto writer, auto fill) -> int {
      if (!writer.ok()) {
        std::printf("refused: %s\n", writer.status().ToString().c_str());
        return 3;
      }
      const double end = Now() + timeout;
      while (writer->Matched() == 0 && Now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (writer->Matched() == 0) {
        std::printf("no reader matched on %s within %.0f s\n", writer->name().c_str(), timeout);
        return 4;
      }
      auto sample = fill();
      if (auto st = writer->Write(sample); !st.ok()) return Fail(st);
      std::printf("forged %s written to %d reader(s)\n", what.c_str(), writer->Matched());
      std::this_thread::sleep_for(std::chrono::seconds(1));
      return 0;
    };
    std::string cfg = "{}", state = "forged", sup = "goal";
    if (what == "acks")
      return attempt(wire::Writer<law_wire_Ack>::Create(**pp, wire::ActorPartition(actor)), [&] {
        law_wire_Ack a{};
        a.actor_id = actor;
        a.run_id = run_id;
        a.learner_incarnation = 1;
        a.watermark = 1ull << 40;  // "everything you hold is durable"
        return a;
      });
    if (what == "weights")
      return attempt(wire::Writer<law_wire_Weights>::Create(**pp), [&] {
        law_wire_Weights w{};
        w.run_id = run_id;
        w.version = 999;
        w.policy_config_json = wire::BorrowString(cfg);
        w.state_crc = core::Crc32(state);
        w.state = wire::BorrowBytes(state);
        return w;
      });
    return attempt(wire::Writer<law_wire_Control>::Create(**pp), [&] {
      law_wire_Control c{};
      c.wire_version = wire::kWireVersion;
      c.run_id = run_id;
      c.learner_incarnation = 1;
      c.beta = 1;
      c.supervision = wire::BorrowString(sup);
      c.phase = wire::ToWire(wire::Command::kStop);
      return c;
    });
  }

  if (*pub) {
    auto w = wire::Writer<law_wire_Weights>::Create(**pp);
    if (!w.ok()) return Fail(w.status());
    std::string state(bytes, '\0');
    core::Rng rng(version);
    for (auto& c : state) c = static_cast<char>(rng.UniformInt(0, 255));
    const uint32_t crc = core::Crc32(state);
    std::string cfg = "{}";
    law_wire_Weights s{};
    s.run_id = run_id;
    s.version = version;
    s.policy_config_json = wire::BorrowString(cfg);
    s.state_crc = crc;
    s.state = wire::BorrowBytes(state);
    const double t0 = Now();
    if (auto st = w->Write(s); !st.ok()) return Fail(st);
    std::printf("published version %llu bytes %llu crc %08x in %.3f s\n", (unsigned long long)version,
                (unsigned long long)bytes, crc, Now() - t0);
    std::fflush(stdout);
    // Hold: a transient-local sample lives as long as its writer.
    const double end = Now() + hold;
    while (Now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return 0;
  }
  if (*fakes) {
    // Each fake speaks for itself: a status writer in its own partition (as a
    // stranger can make in plain mode), matched before it writes (the topic
    // is best-effort), then deleted.
    const double t0 = Now();
    int sent = 0, unmatched = 0;
    for (int done = 0; done < count; done += batch) {
      std::vector<wire::Writer<law_wire_ActorStatus>> ws;
      for (int i = done; i < std::min(count, done + batch); ++i) {
        auto w = wire::Writer<law_wire_ActorStatus>::Create(**pp, wire::ActorPartition(first_id + i));
        if (!w.ok()) return Fail(w.status());
        ws.push_back(*w);
      }
      for (size_t i = 0; i < ws.size(); ++i) {
        for (int k = 0; k < 200 && ws[i].Matched() < 1; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        law_wire_ActorStatus a{};
        a.actor_id = first_id + static_cast<uint32_t>(done + i);
        a.wire_version = wire::kWireVersion;
        a.incarnation = 1;
        a.run_id = run_id;
        a.state = static_cast<uint8_t>(wire::ActorState::kCollecting);
        if (ws[i].Matched() < 1) ++unmatched;
        if (ws[i].Write(a).ok()) ++sent;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // delivered before the writers go
      for (const auto& w : ws) dds_delete(w.handle());
      if ((done / batch) % 10 == 9 || done + batch >= count)
        std::printf("fake actors: %d of %d sent (%.0f/s)\n", std::min(count, done + batch), count,
                    std::min(count, done + batch) / (Now() - t0));
      std::fflush(stdout);
    }
    std::printf("fake actors: %d statuses sent in %.1f s, %d writers unmatched\n", sent, Now() - t0, unmatched);
    return 0;
  }
  if (*read_acks) {
    auto r = wire::Reader<law_wire_Ack>::Create(**pp, wire::ActorPartition(actor));
    if (!r.ok()) {
      Fail(r.status());
      return 3;
    }
    int got = 0;
    for (const double t0 = Now(); Now() - t0 < timeout;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      auto n = r->Take([&](const law_wire_Ack& a) {
        std::printf("ack for actor %u watermark %llu\n", a.actor_id, (unsigned long long)a.watermark);
        ++got;
      });
      if (!n.ok()) return Fail(n.status());
    }
    std::fflush(stdout);
    return got > 0 ? 0 : 4;
  }
  if (*read) {
    auto r = wire::Reader<law_wire_Weights>::Create(**pp);
    if (!r.ok()) return Fail(r.status());
    auto ws = wire::WaitSet::Create(**pp);
    if (!ws.ok()) return Fail(ws.status());
    (void)ws->Attach(*r);
    const double t0 = Now();
    int got = 0, rc = 0;
    uint64_t last = ~0ull;
    while (Now() - t0 < timeout) {
      ws->Wait(0.5);
      auto n = r->Take([&](const law_wire_Weights& s) {
        const double at = core::UnixSeconds();
        if (s.version == last) return;
        last = s.version;
        const uint32_t crc = core::Crc32(wire::View(s.state));
        if (count == 1) {
          std::printf("weights version %llu bytes %u crc %08x %s after %.3f s\n", (unsigned long long)s.version,
                      s.state._length, crc, crc == s.state_crc ? "verified" : "MISMATCH", Now() - t0);
        } else {
          std::printf("received version %llu bytes %u crc %08x %s unix %.6f\n", (unsigned long long)s.version,
                      s.state._length, crc, crc == s.state_crc ? "verified" : "MISMATCH", at);
        }
        std::fflush(stdout);
        if (crc != s.state_crc) rc = 1;
        ++got;
      });
      if (!n.ok()) return Fail(n.status());
      if (got >= count) return rc;
    }
    if (got == 0)
      std::fprintf(stderr, "error: no weights on %s within %.0f s\n",
                   wire::TopicName(run, wire::Topic::kWeights).c_str(), timeout);
    else
      std::fprintf(stderr, "error: %d of %d weights versions on %s within %.0f s\n", got, count,
                   wire::TopicName(run, wire::Topic::kWeights).c_str(), timeout);
    return 1;
  }
  if (*bcast) {
    auto w = wire::Writer<law_wire_Weights>::Create(**pp);
    if (!w.ok()) return Fail(w.status());
    for (int i = 0; i < 600 && w->Matched() < readers; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (w->Matched() < readers)
      return Fail(core::Status::Unavailable("{} of {} readers matched", w->Matched(), readers));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // readers' waitsets armed
    std::string cfg = "{}";
    for (int v = 1; v <= count; ++v) {
      std::string state(bytes, '\0');
      core::Rng rng(v);
      for (size_t i = 0; i + 8 <= state.size(); i += 8) {
        const uint64_t x = rng.NextU64();
        std::memcpy(&state[i], &x, 8);
      }
      law_wire_Weights s{};
      s.version = static_cast<uint64_t>(v);
      s.policy_config_json = wire::BorrowString(cfg);
      s.state_crc = core::Crc32(state);
      s.state = wire::BorrowBytes(state);
      const double t0 = core::UnixSeconds();
      core::Status st;
      for (int i = 0; i < 30; ++i) {  // as the learner: retry a write held back by slow readers
        st = w->Write(s);
        if (st.code() != core::StatusCode::kUnavailable) break;
      }
      if (!st.ok()) return Fail(st);
      std::printf("publish %d bytes %llu unix %.6f write %.3f s\n", v, (unsigned long long)bytes, t0,
                  core::UnixSeconds() - t0);
      std::fflush(stdout);
      std::this_thread::sleep_for(std::chrono::duration<double>(interval));
    }
    const double end = Now() + hold;
    while (Now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return 0;
  }
  if (*flood) {
    auto split_data = episodes::LoadSplit(dataset, split);
    if (!split_data.ok()) return Fail(split_data.status());
    const auto& eps = split_data->data.episodes;
    if (eps.empty()) return Fail(core::Status::InvalidArgument("{}: split '{}' has no episodes", dataset, split));
    auto w = wire::Writer<law_wire_Trajectory>::Create(**pp, wire::ActorPartition(actor));
    if (!w.ok()) return Fail(w.status());
    auto acks = wire::Reader<law_wire_Ack>::Create(**pp, wire::ActorPartition(actor));
    if (!acks.ok()) return Fail(acks.status());
    // Records are encoded on a producer thread, a few ahead of the writer, so
    // the loop measures the wire rather than protobuf (and memory stays bounded);
    // with --pre-encode all of them before the clock starts.
    std::vector<store::TrajectoryRecord> recs;
    for (int i = 0; i < distinct; ++i) recs.push_back(FloodRecord(eps[i % eps.size()], actor, run_id, 0, steps, size));
    std::mutex qmu;
    std::condition_variable qcv;
    std::deque<std::string> queue;
    double encode_s = 0;
    const int ahead = pre_encode ? std::max(count, 1) : 8;
    std::thread producer([&] {
      for (int i = 0; i < count; ++i) {
        auto& r = recs[i % distinct];
        r.seq = first_seq + i;
        const double e0 = Now();
        std::string bytes = store::EncodeTrajectory(r);
        encode_s += Now() - e0;
        std::unique_lock lock(qmu);
        qcv.wait(lock, [&] { return static_cast<int>(queue.size()) < ahead; });
        queue.push_back(std::move(bytes));
        qcv.notify_all();
      }
    });
    for (int i = 0; i < 200 && w->Matched() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (w->Matched() == 0) {
      producer.detach();
      return Fail(core::Status::Unavailable("no reader on {}", w->name()));
    }
    {
      std::unique_lock lock(qmu);  // start with a full queue
      qcv.wait(lock, [&] { return static_cast<int>(queue.size()) >= std::min(ahead, count); });
    }
    const double t0 = Now();
    const double u0 = core::UnixSeconds();
    uint64_t retries = 0;
    double total = 0;
    for (int i = 0; i < count; ++i) {
      std::string payload;
      {
        std::unique_lock lock(qmu);
        qcv.wait(lock, [&] { return !queue.empty(); });
        payload = std::move(queue.front());
        queue.pop_front();
        qcv.notify_all();
      }
      total += static_cast<double>(payload.size());
      law_wire_Trajectory s{};
      s.actor_id = actor;
      s.run_id = run_id;
      s.seq = first_seq + i;
      s.policy_version = 0;
      s.record = wire::BorrowBytes(payload);
      core::Status st;
      while (true) {
        st = w->Write(s);
        if (st.code() != core::StatusCode::kUnavailable) break;
        ++retries;  // the reader is 64 samples behind for a second: try again
      }
      if (!st.ok()) {
        producer.detach();
        return Fail(st);
      }
    }
    producer.join();
    const double sent = Now() - t0;
    std::printf(
        "flood: sent %d records (%.0f bytes each) in %.3f s: %.1f records/s %.1f MB/s (%llu blocked writes; encoding "
        "%.3f s on its own thread)\n",
        count, total / count, sent, count / sent, total / sent / 1e6, (unsigned long long)retries, encode_s);
    std::fflush(stdout);
    if (ack_timeout <= 0) return 0;
    const uint64_t want = first_seq + count;
    uint64_t watermark = 0;
    while (Now() - t0 < ack_timeout && watermark < want) {
      auto n = acks->Take([&](const law_wire_Ack& a) {
        if (a.actor_id == actor && a.run_id == run_id) watermark = std::max<uint64_t>(watermark, a.watermark);
      });
      if (!n.ok()) return Fail(n.status());
      if (watermark < want) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    const double acked = Now() - t0;
    if (watermark < want)
      return Fail(core::Status::Unavailable("acked up to seq {} of {} within {} s", watermark, want, ack_timeout));
    std::printf("flood: acked %d records in %.3f s: %.1f records/s %.1f MB/s (from unix %.3f)\n", count, acked,
                count / acked, total / acked / 1e6, u0);
    return 0;
  }
  // inject
  auto w = wire::Writer<law_wire_Trajectory>::Create(**pp, partition.empty() ? wire::ActorPartition(actor) : partition);
  if (!w.ok()) return Fail(w.status());
  store::TrajectoryRecord rec = ValidRecord(actor, run_id, seq, episode);
  std::string payload;
  if (kind == "garbage") {
    payload = "this is not a protobuf trajectory \xff\xfe\x01";
  } else if (kind == "nan") {
    rec.steps[1].pose.position.x() = NAN;
    payload = store::EncodeTrajectory(rec);
  } else if (kind == "oversized") {
    payload.assign(80u << 20, 'x');  // above the learner's max_record_bytes default (64 MiB)
  } else if (kind == "schema" || kind == "unknown-episode" || kind == "run" || kind == "valid") {
    if (kind == "run") rec.run_id = run_id ^ 0x5a5a;
    payload = store::EncodeTrajectory(rec);
    if (kind == "schema") {
      // schema_version is field 15 (varint): rewrite 1 -> 99 at the end of the record.
      const std::string tag = std::string("\x78\x01", 2);
      auto pos = payload.rfind(tag);
      if (pos == std::string::npos) return Fail(core::Status::Internal("schema_version field not found"));
      payload[pos + 1] = 99;
    }
  } else {
    return Fail(core::Status::InvalidArgument("unknown --kind {}", kind));
  }
  // Wait (bounded) for the learner's reader before writing: volatile samples
  // written before matching are not delivered.
  for (int i = 0; i < 200 && w->Matched() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (w->Matched() == 0) return Fail(core::Status::Unavailable("no reader on {}", w->name()));
  law_wire_Trajectory s{};
  s.actor_id = actor;
  s.run_id = kind == "run" ? rec.run_id : run_id;
  s.seq = seq;
  s.record = wire::BorrowBytes(payload);
  if (auto st = w->Write(s); !st.ok()) return Fail(st);
  std::printf("injected %s (%zu bytes) as actor %u seq %llu\n", kind.c_str(), payload.size(), actor,
              (unsigned long long)seq);
  std::this_thread::sleep_for(std::chrono::seconds(2));  // let reliable delivery complete
  return 0;
}
