#include <climits>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/core/fileio.h"
#include "common/episodes/episode.h"

namespace law::episodes {
namespace {

using core::Result;
using core::Status;
using json = nlohmann::json;

// ---- reading ------------------------------------------------------------

Result<json> ParseFile(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadMaybeGzip(path));
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status::Corruption("{}: not valid JSON ({} bytes)", path, text.size());
  return j;
}

Result<float> Number(const json& j, const std::string& where) {
  if (!j.is_number()) return Status::Corruption("{}: expected a number, got {}", where, j.dump().substr(0, 40));
  double v = j.get<double>();
  if (!std::isfinite(v)) return Status::Corruption("{}: value {} is not finite", where, v);
  if (std::fabs(v) > std::numeric_limits<float>::max())
    return Status::Corruption("{}: value {} is not finite as a 32-bit float", where, v);
  return static_cast<float>(v);
}

// An integer that fits an int (get<int>() would read 2^32 + 5 as 5).
bool IsInt(const json& j) {
  if (j.is_number_unsigned()) return j.get<uint64_t>() <= static_cast<uint64_t>(INT_MAX);
  return j.is_number_integer() && j.get<int64_t>() >= INT_MIN && j.get<int64_t>() <= INT_MAX;
}

Result<Vec3> Point(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3)
    return Status::Corruption("{}: expected [x, y, z], got {}", where, j.dump().substr(0, 60));
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    LAW_ASSIGN_OR_RETURN(v[i], Number(j[i], where + "[" + std::to_string(i) + "]"));
  }
  return v;
}

Result<std::vector<Vec3>> Points(const json& j, const std::string& where) {
  if (!j.is_array()) return Status::Corruption("{}: expected a list of points", where);
  std::vector<Vec3> out;
  out.reserve(j.size());
  for (size_t i = 0; i < j.size(); ++i) {
    LAW_ASSIGN_OR_RETURN(Vec3 p, Point(j[i], where + "[" + std::to_string(i) + "]"));
    out.push_back(p);
  }
  return out;
}

const json& Field(const json& obj, const char* key, const std::string& where, Status* st) {
  static const json kNull;
  if (!obj.is_object() || !obj.contains(key)) {
    *st = Status::Corruption("{}: missing field '{}'", where, key);
    return kNull;
  }
  return obj.at(key);
}

Result<Episode> ParseEpisode(const json& e, const std::string& where_in) {
  Episode ep;
  Status st;
  std::string where = where_in;
  const json& id = Field(e, "episode_id", where, &st);
  LAW_RETURN_IF_ERROR(st);
  if (id.is_number_integer()) {
    ep.episode_id = std::to_string(id.get<int64_t>());
    ep.id_is_int = true;
  } else if (id.is_string()) {
    ep.episode_id = id.get<std::string>();
    ep.id_is_int = false;
  } else {
    return Status::Corruption("{}: episode_id must be an integer or a string, got {}", where, id.dump());
  }
  where += " (episode_id " + ep.episode_id + ")";
  if (e.contains("trajectory_id") && e["trajectory_id"].is_number_integer())
    ep.trajectory_id = e["trajectory_id"].get<int64_t>();
  const json& scene = Field(e, "scene_id", where, &st);
  LAW_RETURN_IF_ERROR(st);
  if (!scene.is_string()) return Status::Corruption("{}: scene_id must be a string", where);
  ep.scene_id = scene.get<std::string>();
  const json& sp = Field(e, "start_position", where, &st);
  LAW_RETURN_IF_ERROR(st);
  LAW_ASSIGN_OR_RETURN(ep.start_position, Point(sp, where + ": start_position"));
  const json& sr = Field(e, "start_rotation", where, &st);
  LAW_RETURN_IF_ERROR(st);
  if (!sr.is_array() || sr.size() != 4) return Status::Corruption("{}: start_rotation must be [x, y, z, w]", where);
  for (int i = 0; i < 4; ++i) {
    LAW_ASSIGN_OR_RETURN(ep.start_rotation[i], Number(sr[i], where + ": start_rotation"));
  }
  float qn = std::sqrt(ep.start_rotation[0] * ep.start_rotation[0] + ep.start_rotation[1] * ep.start_rotation[1] +
                       ep.start_rotation[2] * ep.start_rotation[2] + ep.start_rotation[3] * ep.start_rotation[3]);
  if (std::fabs(qn - 1.0f) > 1e-3f) return Status::Corruption("{}: start_rotation has norm {}, expected 1", where, qn);
  if (e.contains("info") && e["info"].contains("geodesic_distance")) {
    LAW_ASSIGN_OR_RETURN(ep.geodesic_distance,
                         Number(e["info"]["geodesic_distance"], where + ": info.geodesic_distance"));
  }
  const json& goals = Field(e, "goals", where, &st);
  LAW_RETURN_IF_ERROR(st);
  if (!goals.is_array() || goals.empty()) return Status::Corruption("{}: goals must be a non-empty list", where);
  for (size_t i = 0; i < goals.size(); ++i) {
    Goal g;
    std::string gw = where + ": goals[" + std::to_string(i) + "]";
    const json& pos = Field(goals[i], "position", gw, &st);
    LAW_RETURN_IF_ERROR(st);
    LAW_ASSIGN_OR_RETURN(g.position, Point(pos, gw + ".position"));
    if (goals[i].contains("radius") && !goals[i]["radius"].is_null()) {
      LAW_ASSIGN_OR_RETURN(g.radius, Number(goals[i]["radius"], gw + ".radius"));
    }
    ep.goals.push_back(g);
  }
  if (e.contains("reference_path")) {
    LAW_ASSIGN_OR_RETURN(ep.reference_path, Points(e["reference_path"], where + ": reference_path"));
  }
  const json& ins = Field(e, "instruction", where, &st);
  LAW_RETURN_IF_ERROR(st);
  if (ins.contains("instruction_text") && ins["instruction_text"].is_string())
    ep.instruction_text = ins["instruction_text"].get<std::string>();
  if (ins.contains("instruction_tokens")) {
    const json& toks = ins["instruction_tokens"];
    if (!toks.is_array()) return Status::Corruption("{}: instruction_tokens must be a list", where);
    for (size_t i = 0; i < toks.size(); ++i) {
      if (!IsInt(toks[i]))
        return Status::Corruption("{}: instruction_tokens[{}] = {} is not an integer", where, i, toks[i].dump());
      ep.instruction_tokens.push_back(toks[i].get<int>());
    }
  }
  if (e.contains("sub_instructions")) {
    if (!e["sub_instructions"].is_array()) return Status::Corruption("{}: sub_instructions must be a list", where);
    for (const auto& s : e["sub_instructions"]) {
      SubInstruction si;
      if (!s.is_object() || !s.contains("text") || !s.contains("start_waypoint") || !s.contains("end_waypoint"))
        return Status::Corruption("{}: sub_instructions entries need text, start_waypoint, end_waypoint", where);
      if (!s["text"].is_string() || !IsInt(s["start_waypoint"]) || !IsInt(s["end_waypoint"]))
        return Status::Corruption("{}: sub-instruction {} needs a string text and integer waypoints", where,
                                  s.dump().substr(0, 80));
      si.text = s["text"].get<std::string>();
      si.start_waypoint = s["start_waypoint"].get<int>();
      si.end_waypoint = s["end_waypoint"].get<int>();
      int n = static_cast<int>(ep.reference_path.size());
      if (si.start_waypoint < 0 || si.end_waypoint < si.start_waypoint || si.end_waypoint >= n)
        return Status::Corruption("{}: sub-instruction '{}' maps to waypoints [{}, {}] of {}", where, si.text,
                                  si.start_waypoint, si.end_waypoint, n);
      ep.sub_instructions.push_back(si);
    }
  }
  ep.raw_json = e.dump();
  return ep;
}

// ---- writing: known fields are merged into the object as read ----------

void PutFloat(json& slot, float v) {
  if (slot.is_number() && static_cast<float>(slot.get<double>()) == v) return;  // unchanged: keep its digits
  slot = static_cast<double>(v);
}

void PutPoint(json& slot, const Vec3& p) {
  if (!slot.is_array() || slot.size() != 3) slot = json::array({0.0, 0.0, 0.0});
  for (int i = 0; i < 3; ++i) PutFloat(slot[i], p[i]);
}

void PutPoints(json& slot, const std::vector<Vec3>& pts) {
  if (!slot.is_array() || slot.size() != pts.size()) slot = json::array();
  while (slot.size() < pts.size()) slot.push_back(json::array());
  for (size_t i = 0; i < pts.size(); ++i) PutPoint(slot[i], pts[i]);
}

json EpisodeJson(const Episode& ep) {
  json e = ep.raw_json.empty() ? json::object() : json::parse(ep.raw_json);
  if (ep.id_is_int) {
    try {
      e["episode_id"] = std::stoll(ep.episode_id);
    } catch (...) {
      e["episode_id"] = ep.episode_id;
    }
  } else {
    e["episode_id"] = ep.episode_id;
  }
  if (!e.contains("trajectory_id") || !e["trajectory_id"].is_number_integer() ||
      e["trajectory_id"].get<int64_t>() != ep.trajectory_id)
    e["trajectory_id"] = ep.trajectory_id;
  e["scene_id"] = ep.scene_id;
  PutPoint(e["start_position"], ep.start_position);
  json& rot = e["start_rotation"];
  if (!rot.is_array() || rot.size() != 4) rot = json::array({0.0, 0.0, 0.0, 0.0});
  for (int i = 0; i < 4; ++i) PutFloat(rot[i], ep.start_rotation[i]);
  if (!e["info"].is_object()) e["info"] = json::object();
  PutFloat(e["info"]["geodesic_distance"], ep.geodesic_distance);
  json& goals = e["goals"];
  if (!goals.is_array() || goals.size() != ep.goals.size()) goals = json::array();
  while (goals.size() < ep.goals.size()) goals.push_back(json::object());
  for (size_t i = 0; i < ep.goals.size(); ++i) {
    PutPoint(goals[i]["position"], ep.goals[i].position);
    PutFloat(goals[i]["radius"], ep.goals[i].radius);
  }
  PutPoints(e["reference_path"], ep.reference_path);
  if (!e["instruction"].is_object()) e["instruction"] = json::object();
  e["instruction"]["instruction_text"] = ep.instruction_text;
  e["instruction"]["instruction_tokens"] = ep.instruction_tokens;
  if (!ep.sub_instructions.empty()) {
    json subs = json::array();
    for (const auto& s : ep.sub_instructions)
      subs.push_back({{"text", s.text}, {"start_waypoint", s.start_waypoint}, {"end_waypoint", s.end_waypoint}});
    e["sub_instructions"] = subs;
  } else {
    e.erase("sub_instructions");
  }
  return e;
}

json VocabJson(const Vocabulary& v) {
  json j = v.raw_json.empty() ? json::object() : json::parse(v.raw_json);
  j["word_list"] = v.words();
  bool same = j.contains("itos") && j["itos"] == json(v.words());
  if (!same) {
    json stoi = json::object();
    for (int i = 0; i < v.size(); ++i) stoi[v.words()[i]] = i;
    j["word2idx_dict"] = stoi;
    j["stoi"] = stoi;
    j["itos"] = v.words();
  }
  j["num_vocab"] = v.size();
  j["UNK_INDEX"] = Vocabulary::kUnk;
  j["PAD_INDEX"] = Vocabulary::kPad;
  return j;
}

}  // namespace

Result<Dataset> LoadDataset(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(json j, ParseFile(path));
  if (!j.is_object() || !j.contains("episodes") || !j["episodes"].is_array())
    return Status::Corruption("{}: expected an object with an 'episodes' list", path);
  Dataset d;
  if (j.contains("instruction_vocab")) {
    const json& v = j["instruction_vocab"];
    if (!v.contains("word_list") || !v["word_list"].is_array())
      return Status::Corruption("{}: instruction_vocab has no word_list", path);
    std::vector<std::string> words;
    for (const auto& w : v["word_list"]) {
      if (!w.is_string())
        return Status::Corruption("{}: instruction_vocab.word_list holds a non-string {}", path, w.dump());
      words.push_back(w.get<std::string>());
    }
    auto vocab = Vocabulary::FromWords(std::move(words));
    if (!vocab.ok()) return vocab.status().WithContext(path);
    d.vocab = std::move(vocab).value();
    d.vocab.raw_json = v.dump();
  }
  const json& eps = j["episodes"];
  d.episodes.reserve(eps.size());
  for (size_t i = 0; i < eps.size(); ++i) {
    auto ep = ParseEpisode(eps[i], path + ": episodes[" + std::to_string(i) + "]");
    if (!ep.ok()) return ep.status();
    for (int t : ep->instruction_tokens)
      if (d.vocab.size() > 0 && (t < 0 || t >= d.vocab.size()))
        return Status::Corruption("{}: episode {}: token id {} outside the vocabulary of {}", path, ep->episode_id, t,
                                  d.vocab.size());
    d.episodes.push_back(std::move(ep).value());
  }
  j.erase("episodes");
  d.raw_json = j.dump();
  return d;
}

Status SaveDataset(const Dataset& d, const std::string& path) {
  json j = d.raw_json.empty() ? json::object() : json::parse(d.raw_json);
  json eps = json::array();
  for (const auto& ep : d.episodes) eps.push_back(EpisodeJson(ep));
  j["episodes"] = std::move(eps);
  if (d.vocab.size() > 0) j["instruction_vocab"] = VocabJson(d.vocab);
  return core::WriteMaybeGzipAtomic(path, j.dump());
}

Result<GroundTruthMap> LoadGroundTruth(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(json j, ParseFile(path));
  if (!j.is_object()) return Status::Corruption("{}: expected an object keyed by episode_id", path);
  GroundTruthMap out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    std::string where = path + ": episode " + it.key();
    const json& v = it.value();
    GroundTruth gt;
    Status st;
    const json& loc = Field(v, "locations", where, &st);
    LAW_RETURN_IF_ERROR(st);
    LAW_ASSIGN_OR_RETURN(gt.locations, Points(loc, where + ": locations"));
    const json& acts = Field(v, "actions", where, &st);
    LAW_RETURN_IF_ERROR(st);
    if (!acts.is_array()) return Status::Corruption("{}: actions must be a list", where);
    for (const auto& a : acts) {
      if (!IsInt(a) || a.get<int>() < 0 || a.get<int>() > 3)
        return Status::Corruption("{}: action {} is not one of 0..3", where, a.dump());
      gt.actions.push_back(a.get<int>());
    }
    if (v.contains("forward_steps") && IsInt(v["forward_steps"])) gt.forward_steps = v["forward_steps"].get<int>();
    gt.raw_json = v.dump();
    out.emplace(it.key(), std::move(gt));
  }
  return out;
}

Status SaveGroundTruth(const GroundTruthMap& gt, const std::string& path) {
  json j = json::object();
  for (const auto& [id, g] : gt) {
    json v = g.raw_json.empty() ? json::object() : json::parse(g.raw_json);
    PutPoints(v["locations"], g.locations);
    v["actions"] = g.actions;
    v["forward_steps"] = g.forward_steps;
    j[id] = std::move(v);
  }
  return core::WriteMaybeGzipAtomic(path, j.dump());
}

Result<Embeddings> LoadEmbeddings(const std::string& path, int expect_rows) {
  LAW_ASSIGN_OR_RETURN(json j, ParseFile(path));
  if (!j.is_array() || j.empty() || !j[0].is_array())
    return Status::Corruption("{}: expected a list of embedding rows", path);
  Embeddings e;
  e.rows = static_cast<int>(j.size());
  e.dim = static_cast<int>(j[0].size());
  if (expect_rows >= 0 && e.rows != expect_rows)
    return Status::Corruption("{}: {} rows of embeddings for a vocabulary of {}", path, e.rows, expect_rows);
  e.values.reserve(static_cast<size_t>(e.rows) * e.dim);
  for (int r = 0; r < e.rows; ++r) {
    if (!j[r].is_array() || static_cast<int>(j[r].size()) != e.dim)
      return Status::Corruption("{}: row {} has {} values, row 0 has {}", path, r, j[r].is_array() ? j[r].size() : 0,
                                e.dim);
    for (const auto& x : j[r]) {
      LAW_ASSIGN_OR_RETURN(float f, Number(x, path + ": row " + std::to_string(r)));
      e.values.push_back(f);
    }
  }
  return e;
}

std::string SplitPath(const std::string& dir, const std::string& split) {
  return dir + "/" + split + "/" + split + ".json.gz";
}
std::string GroundTruthPath(const std::string& dir, const std::string& split) {
  return dir + "/" + split + "/" + split + "_gt.json.gz";
}

const GroundTruth* Split::Gt(const std::string& episode_id) const {
  auto it = gt.find(episode_id);
  return it == gt.end() ? nullptr : &it->second;
}

Result<Split> LoadSplit(const std::string& dir, const std::string& split, bool require_gt) {
  Split s;
  LAW_ASSIGN_OR_RETURN(s.data, LoadDataset(SplitPath(dir, split)));
  const std::string gt_path = GroundTruthPath(dir, split);
  if (require_gt || std::filesystem::exists(gt_path)) {
    LAW_ASSIGN_OR_RETURN(s.gt, LoadGroundTruth(gt_path));
  }
  return s;
}

}  // namespace law::episodes
