// The VLN-CE dataset readers (common/episodes: LoadDataset for {split}.json[.gz],
// LoadGroundTruth for {split}_gt.json[.gz], LoadEmbeddings) on arbitrary bytes.
// What loads must hold only finite numbers and in-range references, and must save and
// load again to the same values (SaveDataset keeps every field it read).
//
// An input may start with a line "#N K" (json_substitute.h): then the readers get the
// rest with one value replaced by a value of another type or range.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/episodes/episode.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/json_substitute.h"

namespace {

namespace ep = law::episodes;

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "dataset_fuzz: %s\n", what);
  std::abort();
}

bool Finite(const ep::Vec3& v) { return v.allFinite(); }

// What the reader promises of what it returns (episode.h, dataset_io.cc's checks).
void CheckLoaded(const ep::Dataset& d) {
  for (const auto& e : d.episodes) {
    bool finite = Finite(e.start_position) && std::isfinite(e.geodesic_distance) && !e.goals.empty();
    for (float q : e.start_rotation) finite = finite && std::isfinite(q);
    for (const auto& g : e.goals) finite = finite && Finite(g.position) && std::isfinite(g.radius);
    for (const auto& p : e.reference_path) finite = finite && Finite(p);
    if (!finite) Fail("a loaded episode holds a number that is not finite (or no goal)");
    for (const auto& s : e.sub_instructions)
      if (s.start_waypoint < 0 || s.end_waypoint < s.start_waypoint ||
          s.end_waypoint >= static_cast<int>(e.reference_path.size()))
        Fail("a loaded sub-instruction maps to waypoints outside the reference path");
    if (d.vocab.size() > 0)
      for (int t : e.instruction_tokens)
        if (t < 0 || t >= d.vocab.size()) Fail("a loaded token id is outside the vocabulary");
  }
}

bool SameEpisode(const ep::Episode& a, const ep::Episode& b) {
  if (a.episode_id != b.episode_id || a.trajectory_id != b.trajectory_id || a.scene_id != b.scene_id ||
      a.start_position != b.start_position || a.start_rotation != b.start_rotation ||
      a.geodesic_distance != b.geodesic_distance || a.reference_path != b.reference_path ||
      a.instruction_text != b.instruction_text || a.instruction_tokens != b.instruction_tokens ||
      a.goals.size() != b.goals.size() || a.sub_instructions.size() != b.sub_instructions.size())
    return false;
  for (size_t i = 0; i < a.goals.size(); ++i)
    if (a.goals[i].position != b.goals[i].position || a.goals[i].radius != b.goals[i].radius) return false;
  for (size_t i = 0; i < a.sub_instructions.size(); ++i)
    if (a.sub_instructions[i].text != b.sub_instructions[i].text ||
        a.sub_instructions[i].start_waypoint != b.sub_instructions[i].start_waypoint ||
        a.sub_instructions[i].end_waypoint != b.sub_instructions[i].end_waypoint)
      return false;
  return true;
}

void RoundTripDataset(const ep::Dataset& d) {
  const std::string path = law::fuzz::ScratchDir() + "/dataset.json";
  if (!ep::SaveDataset(d, path).ok()) Fail("SaveDataset failed on a dataset that loaded");
  auto back = ep::LoadDataset(path);
  if (!back.ok()) Fail("a saved dataset does not load again");
  if (back->episodes.size() != d.episodes.size() || back->vocab.words() != d.vocab.words())
    Fail("a saved dataset loads with other episodes or another vocabulary");
  for (size_t i = 0; i < d.episodes.size(); ++i)
    if (!SameEpisode(d.episodes[i], back->episodes[i])) Fail("a saved episode loads with other values");
}

void RoundTripGroundTruth(const ep::GroundTruthMap& gt) {
  const std::string path = law::fuzz::ScratchDir() + "/gt.json";
  if (!ep::SaveGroundTruth(gt, path).ok()) Fail("SaveGroundTruth failed on ground truth that loaded");
  auto back = ep::LoadGroundTruth(path);
  if (!back.ok()) Fail("saved ground truth does not load again");
  if (back->size() != gt.size()) Fail("saved ground truth loads with other episodes");
  for (const auto& [id, g] : gt) {
    auto it = back->find(id);
    if (it == back->end() || it->second.locations != g.locations || it->second.actions != g.actions ||
        it->second.forward_steps != g.forward_steps)
      Fail("saved ground truth loads with other values");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  law::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static law::fuzz::MemoryFile file("dataset_fuzz");
  const std::string& path = file.Write(law::fuzz::SubstituteJsonValue(law::fuzz::AsView(data, size)));
  if (auto d = ep::LoadDataset(path); d.ok()) {
    CheckLoaded(*d);
    RoundTripDataset(*d);
  }
  if (auto gt = ep::LoadGroundTruth(path); gt.ok()) {
    for (const auto& [id, g] : *gt)
      for (const auto& p : g.locations)
        if (!Finite(p)) Fail("loaded ground truth holds a location that is not finite");
    RoundTripGroundTruth(*gt);
  }
  (void)ep::LoadEmbeddings(path);
  return 0;
}
