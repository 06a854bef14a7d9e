// VLN-CE episodes, ground truth and vocabulary, as in the R2R VLN-CE files
// ({split}.json.gz, {split}_gt.json.gz, embeddings.json.gz). Every field of a
// file is kept: typed fields are parsed out, and the original JSON of each
// object is held so that unknown fields (at any depth) are written back as read.
#pragma once

#include <array>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/core/status.h"
#include "common/geometry/geometry.h"

namespace law::episodes {

using geometry::Vec3;

struct Goal {
  Vec3 position = Vec3::Zero();
  float radius = 3.0f;
};

// A phrase of the instruction and the reference_path waypoints it covers
// (0-based, inclusive), as FG-R2R maps sub-instructions to panorama nodes.
struct SubInstruction {
  std::string text;
  int start_waypoint = 0;
  int end_waypoint = 0;
};

struct Episode {
  std::string episode_id;  // as text; `id_is_int` says how the file wrote it
  bool id_is_int = true;
  int64_t trajectory_id = 0;
  std::string scene_id;  // e.g. "mp3d/s8pcmisQ38h/s8pcmisQ38h.glb"
  Vec3 start_position = Vec3::Zero();
  std::array<float, 4> start_rotation = {0, 0, 0, 1};  // x, y, z, w
  float geodesic_distance = 0;                         // info.geodesic_distance
  std::vector<Goal> goals;
  std::vector<Vec3> reference_path;  // panorama nodes, start first, goal last
  std::string instruction_text;
  std::vector<int> instruction_tokens;           // padded with 0 to the dataset's length
  std::vector<SubInstruction> sub_instructions;  // our extra field; empty for R2R
  std::string raw_json;                          // the object as read (for unknown fields); empty when built in code

  geometry::Quat StartQuat() const { return geometry::QuatFromXyzw(start_rotation); }
  const Vec3& goal() const { return goals.front().position; }
};

// Ground truth of one episode: the dense reference (positions after each forward
// step, start included), the follower's actions (ending in STOP) and forward count.
struct GroundTruth {
  std::vector<Vec3> locations;
  std::vector<int> actions;
  int forward_steps = 0;
  std::string raw_json;
};

class Vocabulary {
 public:
  static constexpr int kPad = 0;
  static constexpr int kUnk = 1;

  Vocabulary() = default;
  // `words` in index order; words[0] must be "<pad>" and words[1] "<unk>".
  static core::Result<Vocabulary> FromWords(std::vector<std::string> words);

  int size() const { return static_cast<int>(words_.size()); }
  const std::vector<std::string>& words() const { return words_; }
  // Index of `word`, or kUnk (and ++*unknown if given) when it is not in the vocabulary.
  int Lookup(const std::string& word, int* unknown = nullptr) const;
  bool Contains(const std::string& word) const { return index_.count(word) != 0; }
  // VLN-CE tokenisation (habitat VocabDict.tokenize): lower-case, "'s" split off,
  // ',' and '?' removed, split on runs of characters other than letters, digits,
  // '_' and '-', punctuation runs kept as tokens.
  static std::vector<std::string> Tokenize(const std::string& text);
  // Token ids padded with kPad to `length` (0 = no padding); unknown words counted.
  std::vector<int> Encode(const std::string& text, size_t length, int* unknown = nullptr) const;

  std::string raw_json;  // the instruction_vocab object as read

 private:
  std::vector<std::string> words_;
  std::unordered_map<std::string, int> index_;
};

struct Dataset {
  std::vector<Episode> episodes;
  Vocabulary vocab;
  std::string raw_json;  // top-level object as read, without "episodes"
};

using GroundTruthMap = std::map<std::string, GroundTruth>;  // by episode_id

core::Result<Dataset> LoadDataset(const std::string& path);
core::Status SaveDataset(const Dataset& d, const std::string& path);
core::Result<GroundTruthMap> LoadGroundTruth(const std::string& path);
core::Status SaveGroundTruth(const GroundTruthMap& gt, const std::string& path);

// GloVe rows in vocabulary order.
struct Embeddings {
  int rows = 0;
  int dim = 0;
  std::vector<float> values;  // rows * dim
};
core::Result<Embeddings> LoadEmbeddings(const std::string& path, int expect_rows = -1);

// A split with its ground truth (empty when the split has no _gt file).
struct Split {
  Dataset data;
  GroundTruthMap gt;
  // The gt entry of an episode, or null.
  const GroundTruth* Gt(const std::string& episode_id) const;
};
// DIR/{split}/{split}.json.gz and, when it exists, {split}_gt.json.gz (a
// damaged gt file is an error; a missing one only when `require_gt`).
core::Result<Split> LoadSplit(const std::string& dir, const std::string& split, bool require_gt = false);

// "data/R2R_VLNCE_v1-3/{split}/{split}.json.gz" and "..._gt.json.gz" under `dir`.
std::string SplitPath(const std::string& dir, const std::string& split);
std::string GroundTruthPath(const std::string& dir, const std::string& split);

}  // namespace law::episodes
