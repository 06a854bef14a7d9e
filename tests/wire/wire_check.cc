// law-wire-check: a separate DDS participant for the service's tests and
// benchmarks. Modes:
//   publish-weights --bytes N   publish one Weights sample of N bytes, then hold
//                               it (transient-local) for --hold seconds
//   read-weights                join late, wait for the current weights, verify
//                               the CRC, print "weights version V bytes N crc C"
//   inject --kind K             publish one malformed trajectory (garbage,
//                               schema, nan, oversized, unknown-episode, run) on the
//                               trajectory topic, as actor --actor-id
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "common/core/fileio.h"
#include "common/core/rng.h"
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

}  // namespace

int main(int argc, char** argv) {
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
  auto* read = app.add_subcommand("read-weights", "join late and read the current weights");
  double timeout = 60;
  read->add_option("--timeout", timeout, "seconds to wait");
  auto* inject = app.add_subcommand("inject", "publish one malformed trajectory");
  std::string kind = "garbage", episode = "no-such-episode";
  uint32_t actor = 900;
  uint64_t run_id = 0, seq = 0;
  inject->add_option("--kind", kind, "garbage|schema|nan|oversized|unknown-episode|run|valid")->required();
  inject->add_option("--actor-id", actor, "sender actor id");
  inject->add_option("--run-id", run_id, "run id (hex) the record claims")->transform([](std::string s) {
    return std::to_string(std::stoull(s, nullptr, 16));
  });
  inject->add_option("--seq", seq, "seq the record claims");
  inject->add_option("--episode", episode, "episode id for unknown-episode/valid");
  CLI11_PARSE(app, argc, argv);

  auto pp = wire::Participant::Create(domain, run);
  if (!pp.ok()) return Fail(pp.status());

  if (*pub) {
    auto w = wire::Writer<law_wire_Weights>::Create(**pp);
    if (!w.ok()) return Fail(w.status());
    std::string state(bytes, '\0');
    core::Rng rng(version);
    for (auto& c : state) c = static_cast<char>(rng.UniformInt(0, 255));
    const uint32_t crc = core::Crc32(state);
    std::string cfg = "{}";
    law_wire_Weights s{};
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
  if (*read) {
    auto r = wire::Reader<law_wire_Weights>::Create(**pp);
    if (!r.ok()) return Fail(r.status());
    auto ws = wire::WaitSet::Create(**pp);
    if (!ws.ok()) return Fail(ws.status());
    (void)ws->Attach(*r);
    const double t0 = Now();
    while (Now() - t0 < timeout) {
      ws->Wait(0.5);
      bool got = false;
      int rc = 0;
      auto n = r->Take([&](const law_wire_Weights& s) {
        const uint32_t crc = core::Crc32(wire::View(s.state));
        std::printf("weights version %llu bytes %u crc %08x %s after %.3f s\n", (unsigned long long)s.version,
                    s.state._length, crc, crc == s.state_crc ? "verified" : "MISMATCH", Now() - t0);
        rc = crc == s.state_crc ? 0 : 1;
        got = true;
      });
      if (!n.ok()) return Fail(n.status());
      if (got) return rc;
    }
    std::fprintf(stderr, "error: no weights on %s within %.0f s\n", wire::TopicName(run, wire::Topic::kWeights).c_str(),
                 timeout);
    return 1;
  }
  // inject
  auto w = wire::Writer<law_wire_Trajectory>::Create(**pp);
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
