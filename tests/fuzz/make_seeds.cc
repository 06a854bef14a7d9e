// Writes the seed corpora of the fuzz targets from the project's own encoders, so the
// seeds are valid inputs of today's formats (the fuzzers mutate from there):
//   build-fuzz/bin/law_fuzz_seeds tests/fuzz/corpus
// writes OUT/{trajectory,store,dataset,scene}/seed-*. Nothing here comes from the
// real R2R files: every episode, record and scene is made up below.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/episodes/episode.h"
#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"
#include "common/store/trajectory.h"
#include "common/store/trajectory_store.h"
#include "common/wire/protocol.h"
#include "law_wire.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

namespace fs = std::filesystem;
using namespace law;

template <class T>
T OrDie(core::Result<T> r) {
  if (!r.ok()) {
    std::fprintf(stderr, "law_fuzz_seeds: %s\n", r.status().ToString().c_str());
    std::exit(1);
  }
  return std::move(r).value();
}
void OrDie(const core::Status& s) {
  if (!s.ok()) {
    std::fprintf(stderr, "law_fuzz_seeds: %s\n", s.ToString().c_str());
    std::exit(1);
  }
}

// ---- trajectory records ----

store::TrajectoryRecord Record(int steps, int depth_size, int rgb_size, uint64_t seq) {
  store::TrajectoryRecord t;
  t.episode_id = std::to_string(100 + seq);
  t.scene_id = "procedural/house_0/house_0.glb";
  t.instruction_tokens = {12, 7, 99, 3, 0, 0};
  t.depth_size = depth_size;
  t.rgb_size = rgb_size;
  for (int s = 0; s < steps; ++s) {
    store::StepRecord r;
    for (int i = 0; i < depth_size * depth_size; ++i) r.depth.push_back(store::QuantizeDepth(0.1f * (i + s)));
    for (int i = 0; i < rgb_size * rgb_size * 3; ++i) r.rgb.push_back(static_cast<uint8_t>(40 * s + i));
    r.prev_action = s == 0 ? -1 : 1 + s % 3;
    r.oracle_action = s == steps - 1 ? 0 : 1 + (s + 1) % 3;
    r.taken_action = s % 2 ? r.oracle_action : 1;
    r.oracle_action_2 = s % 2 ? -1 : 2;
    r.pose.position = {0.25f * s, 0.0f, -1.5f};
    r.pose.rotation = geometry::Quat(0.9659258f, 0.0f, 0.2588190f, 0.0f);
    r.progress = static_cast<float>(s) / steps;
    t.steps.push_back(std::move(r));
  }
  t.stopped = true;
  t.success = steps > 1;
  t.distance_to_goal = 0.75f;
  t.policy_version = seq;
  t.beta = 0.75f;
  t.actor_id = 3;
  t.run_id = 0x5eed5eed5eedull;
  t.seq = seq;
  t.oracle = "law-pano";
  t.dagger_iteration = static_cast<int>(seq / 2);
  return t;
}

void WriteTrajectorySeeds(const fs::path& dir) {
  fuzz::WriteFileOrDie(dir / "seed-no-steps", store::EncodeTrajectory(Record(0, 1, 1, 0)));
  fuzz::WriteFileOrDie(dir / "seed-one-step", store::EncodeTrajectory(Record(1, 1, 1, 1)));
  fuzz::WriteFileOrDie(dir / "seed-three-steps", store::EncodeTrajectory(Record(3, 2, 2, 2)));
  auto t = Record(2, 2, 1, 3);
  t.oracle = "goal";
  t.stopped = t.success = false;
  t.instruction_tokens.clear();
  fuzz::WriteFileOrDie(dir / "seed-goal-not-stopped", store::EncodeTrajectory(t));
}

// ---- store files (the first byte selects raw or framed, see store_fuzz.cc) ----

void WriteStoreSeeds(const fs::path& dir) {
  const std::vector<std::string> records = {store::EncodeTrajectory(Record(1, 1, 1, 0)),
                                            store::EncodeTrajectory(Record(2, 2, 1, 1)),
                                            store::EncodeTrajectory(Record(1, 1, 2, 2))};
  // As the store writes them: the first record alone, then a batch of two (each batch
  // padded with zeros to a 4 KiB boundary).
  const fs::path tmp = fuzz::ScratchDir() + "/seed-store.log";
  fs::remove(tmp);
  {
    auto s = OrDie(store::TrajectoryStore::Open(tmp.string()));
    OrDie(s.Append(records[0]));
    OrDie(s.AppendBatch({records[1], records[2]}));
  }
  const std::string file = OrDie(core::ReadFile(tmp.string()));
  const std::string raw(1, '\0');
  fuzz::WriteFileOrDie(dir / "seed-raw-three-records", raw + file);
  // Without padding (files written before it): the frames back to back.
  std::string packed;
  for (const auto& r : records) packed += core::EncodeFrame(core::FourCC("LAWT"), 1, r);
  fuzz::WriteFileOrDie(dir / "seed-raw-packed", raw + packed);
  fuzz::WriteFileOrDie(dir / "seed-raw-torn", raw + packed.substr(0, packed.size() - 7));
  std::string damaged = packed;
  damaged[core::kFrameHeaderSize + records[0].size() + core::kFrameHeaderSize + 5] ^= 0x20;  // the second's payload
  fuzz::WriteFileOrDie(dir / "seed-raw-damaged-middle", raw + damaged);
  // Framed: [u16 length][payload] per record.
  std::string framed(1, '\1');
  for (const auto& r : records) {
    framed.push_back(static_cast<char>(r.size() & 0xff));
    framed.push_back(static_cast<char>(r.size() >> 8));
    framed += r;
  }
  fuzz::WriteFileOrDie(dir / "seed-framed-three-records", framed);
  framed[0] = static_cast<char>(1 | 2 | (5 << 2));  // torn: the last 5 bytes cut
  fuzz::WriteFileOrDie(dir / "seed-framed-torn", framed);
}

// ---- datasets (plain JSON: the reader gunzips only files named .gz) ----

episodes::Episode MakeEpisode(int id, bool with_subs) {
  episodes::Episode e;
  e.episode_id = std::to_string(id);
  e.trajectory_id = 4000 + id;
  e.scene_id = "procedural/house_1/house_1.glb";
  e.start_position = {1.5f, 0.0f, -2.25f};
  e.start_rotation = {0.0f, 0.7071068f, 0.0f, 0.7071068f};
  e.geodesic_distance = 6.5f;
  e.goals.push_back({{4.0f, 0.0f, 1.0f}, 3.0f});
  e.reference_path = {{1.5f, 0.0f, -2.25f}, {2.5f, 0.0f, -0.5f}, {4.0f, 0.0f, 1.0f}};
  e.instruction_text = "walk past the sofa into the kitchen and stop by the fridge.";
  e.instruction_tokens = {2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 0, 0};
  if (with_subs) e.sub_instructions = {{"walk past the sofa", 0, 1}, {"stop by the fridge", 1, 2}};
  return e;
}

void WriteDatasetSeeds(const fs::path& dir) {
  episodes::Dataset d;
  d.vocab = OrDie(episodes::Vocabulary::FromWords(
      {"<pad>", "<unk>", "walk", "past", "the", "sofa", "into", "kitchen", "and", "stop", "by", "fridge"}));
  d.episodes = {MakeEpisode(1, true), MakeEpisode(2, false)};
  d.episodes[1].id_is_int = false;
  d.episodes[1].episode_id = "ep-2";
  d.episodes[1].goals[0].radius = 0.5f;
  OrDie(episodes::SaveDataset(d, (dir / "seed-split.json").string()));
  episodes::Dataset no_vocab;
  no_vocab.episodes = {MakeEpisode(7, false)};
  OrDie(episodes::SaveDataset(no_vocab, (dir / "seed-split-no-vocab.json").string()));
  episodes::GroundTruthMap gt;
  gt["1"] = {{{1.5f, 0.0f, -2.25f}, {1.75f, 0.0f, -2.25f}, {2.0f, 0.0f, -2.0f}}, {2, 1, 1, 0}, 2, ""};
  gt["ep-2"] = {{{0.0f, 0.0f, 0.0f}}, {0}, 0, ""};
  OrDie(episodes::SaveGroundTruth(gt, (dir / "seed-gt.json").string()));
  // The same split and ground truth with a "#" line (json_substitute.h): one value replaced
  // by another type's.
  fuzz::WriteFileOrDie(dir / "seed-substitute-split.json",
                       "#\n" + OrDie(core::ReadFile((dir / "seed-split.json").string())));
  fuzz::WriteFileOrDie(dir / "seed-substitute-gt.json", "#\n" + OrDie(core::ReadFile((dir / "seed-gt.json").string())));
  fuzz::WriteFileOrDie(dir / "seed-embeddings.json", "[[0.0, 0.0, 0.0], [0.1, -0.2, 0.3], [1e-3, 2.5, -4]]");
}

// ---- scenes (.glb, optionally + the sidecar after the mark, see scene_fuzz.cc) ----

constexpr std::string_view kSidecarMark = "\n--law-semantics--\n";

void WriteSceneSeeds(const fs::path& dir) {
  scene::Mesh box;
  box.AddBox({0, 0, 0}, {1, 1, 1}, {0, 4, {200, 40, 40}});
  fuzz::WriteFileOrDie(dir / "seed-box.glb", OrDie(scene::EncodeGlb(box)));

  scene::Mesh two;
  two.AddQuad({0, 0, 0}, {0, 0, 2}, {2, 0, 2}, {2, 0, 0}, {0, 1, {90, 90, 90}});
  two.AddQuad({2, 0, 0}, {2, 0, 2}, {4, 0, 2}, {4, 0, 0}, {1, 1, {120, 90, 60}});
  scene::SceneSemantics sem;
  sem.seed = 5;
  for (int r = 0; r < 2; ++r) {
    scene::Room room;
    room.id = r;
    room.type = r ? scene::RoomType::kKitchen : scene::RoomType::kBedroom;
    room.name = scene::RoomTypeName(room.type);
    room.polygon = {{2.0f * r, 0}, {2.0f * r, 2}, {2.0f * r + 2, 2}, {2.0f * r + 2, 0}};
    room.doors = {0};
    sem.rooms.push_back(room);
  }
  sem.doors.push_back({0, {0, 1}, {2, 0, 1}, 1.0f, 1});
  scene::Object obj;
  obj.category = scene::Category::kBed;
  obj.room = 0;
  obj.position = {1, 0, 1};
  obj.bbox = {{0.5f, 0, 0.5f}, {1.5f, 0.5f, 1.5f}};
  sem.objects.push_back(obj);
  const std::string two_glb = OrDie(scene::EncodeGlb(two));
  fuzz::WriteFileOrDie(dir / "seed-two-rooms.glb", two_glb + std::string(kSidecarMark) + scene::SemanticsToJson(sem));
  fuzz::WriteFileOrDie(dir / "seed-two-rooms-substitute.glb",
                       two_glb + std::string(kSidecarMark) + "#\n" + scene::SemanticsToJson(sem));

  // A text glTF (the loader takes .gltf JSON too): one triangle, no indices, buffer as a data URI.
  const std::string triangle =
      R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"scene":0,)"
      R"("nodes":[{"mesh":0,"translation":[0,1,0],"children":[1]},{"mesh":0,"scale":[2,2,2]}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"material":0}]}],)"
      R"("materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.25,1,1]}}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[1,1,0]}],"bufferViews":[{"buffer":0,"byteLength":36}],)"
      R"("buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)"
      R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
  fuzz::WriteFileOrDie(dir / "seed-triangle.gltf", triangle);
  // The triangle with a 2x2 PNG base colour texture (the loader takes its mean colour).
  std::string textured = triangle;
  textured.replace(textured.find(R"("baseColorFactor")"), 0, R"("baseColorTexture":{"index":0},)");
  textured.insert(
      textured.size() - 1,
      R"(,"textures":[{"source":0}],"images":[{"mimeType":"image/png","uri":"data:image/png;base64,)"
      R"(iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAEklEQVR4nGM4oaGhcUKDAUIBAB/uBGEdvUokAAAAAElFTkSuQmCC"}])");
  fuzz::WriteFileOrDie(dir / "seed-triangle-textured.gltf", textured);
  fuzz::WriteFileOrDie(dir / "seed-triangle-substitute.gltf", "#\n" + triangle);

  scene::HouseOptions small;
  small.seed = 1;
  small.min_rooms = small.max_rooms = 4;
  small.furnish = false;
  auto house = OrDie(scene::GenerateHouse(small));
  fuzz::WriteFileOrDie(dir / "seed-house-4-rooms.glb", OrDie(scene::EncodeGlb(house.mesh)) + std::string(kSidecarMark) +
                                                           scene::SemanticsToJson(*house.semantics));
}

// ---- samples off the wire ----

// A Trajectory sample as DDS serializes it (idl/law_wire.idl, @final): the
// encapsulation header (0x0001 XCDR1 or 0x0007 XCDR2, little-endian), then the
// fields at their alignment (8 in XCDR1, at most 4 in XCDR2).
std::string TrajectoryCdr(bool xcdr2, uint32_t actor, uint64_t run, uint64_t seq, uint64_t version,
                          const std::string& record) {
  std::string out = {0, static_cast<char>(xcdr2 ? 7 : 1), 0, 0};
  auto put = [&](auto v) {
    const size_t align = std::min(sizeof(v), xcdr2 ? size_t{4} : size_t{8});
    while ((out.size() - 4) % align) out += '\0';
    out.append(reinterpret_cast<const char*>(&v), sizeof(v));
  };
  put(actor);
  put(run);
  put(seq);
  put(version);
  put(uint32_t{0});  // iteration
  put(static_cast<uint32_t>(record.size()));
  return out + record;
}

void WriteSampleSeeds(const fs::path& out) {
  // trajectory_sample: the contract of tests/fuzz/trajectory_sample_fuzz.cc
  // (run 7, episodes 100.., 4x4 sensors): accepted as they are.
  store::TrajectoryRecord t = Record(3, 4, 4, 0);
  t.actor_id = 3;
  t.run_id = 7;
  t.policy_version = 1;
  const std::string rec = store::EncodeTrajectory(t);
  fuzz::WriteFileOrDie(out / "trajectory_sample" / "seed-xcdr1", TrajectoryCdr(false, 3, 7, 0, 1, rec));
  fuzz::WriteFileOrDie(out / "trajectory_sample" / "seed-xcdr2", TrajectoryCdr(true, 3, 7, 0, 1, rec));
  t.steps.clear();
  fuzz::WriteFileOrDie(out / "trajectory_sample" / "seed-no-steps",
                       TrajectoryCdr(true, 3, 7, 0, 1, store::EncodeTrajectory(t)));
  // The status and result types, serialized by Cyclone: a valid one each, and
  // one that breaks the contract.
  law_wire_ActorStatus a{};
  a.wire_version = wire::kWireVersion;
  a.actor_id = 2;
  a.state = 2;
  a.steps_per_s = 150;
  a.share_render = 0.4f;
  a.rss_mb = 300;
  const fuzz::CdrType actor_status(law_wire_ActorStatus_desc, &a);
  fuzz::WriteFileOrDie(out / "actor_status" / "seed-collecting", actor_status.ToCdr(&a));
  a.steps_per_s = NAN;
  fuzz::WriteFileOrDie(out / "actor_status" / "seed-nan", actor_status.ToCdr(&a));
  law_wire_LearnerStatus l{};
  l.wire_version = wire::kWireVersion;
  l.phase = 2;
  l.beta = 0.5;
  l.loss = 0.8;
  const fuzz::CdrType learner_status(law_wire_LearnerStatus_desc, &l);
  fuzz::WriteFileOrDie(out / "learner_status" / "seed-training", learner_status.ToCdr(&l));
  l.wire_version = 99;
  fuzz::WriteFileOrDie(out / "learner_status" / "seed-other-version", learner_status.ToCdr(&l));
  char split[] = "val_unseen", bad[] = "\xffval";
  law_wire_EvalResult e{};
  e.split = split;
  e.episodes = 10;
  e.sr = e.os = e.spl = e.ndtw = e.sdtw = e.wa = 0.3;
  e.tl = 9;
  e.ne = 6;
  const fuzz::CdrType eval_result(law_wire_EvalResult_desc, &e);
  fuzz::WriteFileOrDie(out / "eval_result" / "seed-val-unseen", eval_result.ToCdr(&e));
  e.split = bad;
  fuzz::WriteFileOrDie(out / "eval_result" / "seed-not-utf8", eval_result.ToCdr(&e));

  // What an actor reads: a valid control, weights and ack of run 0x77 each, and one that breaks the contract.
  char sup[] = "law-pano", huge[] = "law-2147483647";
  law_wire_Control c{};
  c.wire_version = wire::kWireVersion;
  c.run_id = 0x77;
  c.beta = 0.5;
  c.supervision = sup;
  c.policy_version = 3;
  c.policy_crc = 0x1234;
  const fuzz::CdrType control(law_wire_Control_desc, &c);
  fuzz::WriteFileOrDie(out / "control" / "seed-collect", control.ToCdr(&c));
  c.supervision = huge;
  c.run_id = 0x78;
  fuzz::WriteFileOrDie(out / "control" / "seed-other-run", control.ToCdr(&c));
  std::string state = "LAWW weights bytes", cfg = "{\"hidden\": 128}";
  law_wire_Weights w{};
  w.run_id = 0x77;
  w.version = 3;
  w.policy_config_json = cfg.data();
  w.state = {static_cast<uint32_t>(state.size()), static_cast<uint32_t>(state.size()),
             reinterpret_cast<uint8_t*>(state.data()), false};
  w.state_crc = core::Crc32(state);
  const fuzz::CdrType weights(law_wire_Weights_desc, &w);
  fuzz::WriteFileOrDie(out / "weights" / "seed-good", weights.ToCdr(&w));
  w.state_crc ^= 1;
  fuzz::WriteFileOrDie(out / "weights" / "seed-bad-crc", weights.ToCdr(&w));
  uint64_t above[] = {12, 14};
  law_wire_Ack k{};
  k.run_id = 0x77;
  k.watermark = 10;
  k.above = {2, 2, above, false};
  const fuzz::CdrType ack(law_wire_Ack_desc, &k);
  fuzz::WriteFileOrDie(out / "ack" / "seed-good", ack.ToCdr(&k));
  k.watermark = 1ull << 40;
  fuzz::WriteFileOrDie(out / "ack" / "seed-beyond", ack.ToCdr(&k));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: law_fuzz_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* t : {"trajectory", "store", "dataset", "scene", "trajectory_sample", "actor_status", "eval_result",
                        "learner_status", "control", "weights", "ack"})
    fs::create_directories(out / t);
  WriteTrajectorySeeds(out / "trajectory");
  WriteStoreSeeds(out / "store");
  WriteDatasetSeeds(out / "dataset");
  WriteSceneSeeds(out / "scene");
  WriteSampleSeeds(out);
  std::printf("law_fuzz_seeds: wrote the seeds under %s\n", out.c_str());
  return 0;
}
