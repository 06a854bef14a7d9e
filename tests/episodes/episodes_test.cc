#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/core/fileio.h"
#include "common/episodes/episode.h"
#include "tests/testing/fixtures.h"

namespace law::episodes {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path Temp(const std::string& name) {
  fs::path d = fs::temp_directory_path() / "law_episodes_test";
  fs::create_directories(d);
  return d / name;
}

TEST(DatasetIo, RealValSeenLoadsWithEveryField) {
  auto d = LoadDataset(testing::R2RPath("val_seen/val_seen.json.gz"));
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  ASSERT_EQ(d->episodes.size(), 778u);
  EXPECT_EQ(d->vocab.size(), 2504);
  const Episode& e = d->episodes[0];
  EXPECT_EQ(e.episode_id, "1");
  EXPECT_TRUE(e.id_is_int);
  EXPECT_EQ(e.trajectory_id, 37);
  EXPECT_EQ(e.scene_id, "mp3d/s8pcmisQ38h/s8pcmisQ38h.glb");
  EXPECT_FLOAT_EQ(e.start_position.x(), 5.582849979400635f);
  EXPECT_FLOAT_EQ(e.start_rotation[1], 0.9659258262890683f);
  EXPECT_FLOAT_EQ(e.geodesic_distance, 10.39185905456543f);
  ASSERT_EQ(e.goals.size(), 1u);
  EXPECT_FLOAT_EQ(e.goals[0].radius, 3.0f);
  EXPECT_EQ(e.reference_path.size(), 6u);
  EXPECT_EQ(e.instruction_tokens.size(), 200u);
  EXPECT_EQ(e.instruction_tokens[0], 2384);
  EXPECT_EQ(d->vocab.words()[2384], "walk");
}

TEST(DatasetIo, SaveIsLosslessForRealFiles) {
  for (const char* split : {"val_seen", "val_unseen"}) {
    std::string src = testing::R2RPath(std::string(split) + "/" + split + ".json.gz");
    auto d = LoadDataset(src);
    ASSERT_TRUE(d.ok());
    std::string out = Temp(std::string(split) + ".json.gz").string();
    ASSERT_TRUE(SaveDataset(*d, out).ok());
    json a = json::parse(testing::ReadGzip(src)), b = json::parse(testing::ReadGzip(out));
    EXPECT_EQ(a, b) << split;  // every field, every digit
    auto gt = LoadGroundTruth(testing::R2RPath(std::string(split) + "/" + split + "_gt.json.gz"));
    ASSERT_TRUE(gt.ok()) << gt.status().ToString();
    std::string gout = Temp(std::string(split) + "_gt.json.gz").string();
    ASSERT_TRUE(SaveGroundTruth(*gt, gout).ok());
    EXPECT_EQ(json::parse(testing::ReadGzip(testing::R2RPath(std::string(split) + "/" + split + "_gt.json.gz"))),
              json::parse(testing::ReadGzip(gout)));
  }
}

TEST(DatasetIo, UnknownFieldsAndStringIdsSurviveARoundTrip) {
  json j = json::parse(testing::ReadGzip(testing::R2RPath("val_seen/val_seen.json.gz")));
  j["episodes"].erase(j["episodes"].begin() + 3, j["episodes"].end());
  j["episodes"][0]["episode_id"] = "rxr-000017";
  j["episodes"][0]["annotator"] = {{"id", 12}, {"language", "en-US"}};
  j["episodes"][1]["info"]["difficulty"] = "hard";
  j["episodes"][1]["goals"][0]["room"] = "kitchen";
  j["split_note"] = "hand edited";
  std::string in = Temp("extra.json").string();
  std::ofstream(in) << j.dump();
  auto d = LoadDataset(in);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->episodes[0].episode_id, "rxr-000017");
  EXPECT_FALSE(d->episodes[0].id_is_int);
  d->episodes[2].instruction_text = "walk forward";  // an edit is written, the rest kept
  std::string out = Temp("extra_out.json").string();
  ASSERT_TRUE(SaveDataset(*d, out).ok());
  json back = json::parse(*core::ReadFile(out));
  EXPECT_EQ(back["episodes"][0]["episode_id"], "rxr-000017");
  EXPECT_EQ(back["episodes"][0]["annotator"]["language"], "en-US");
  EXPECT_EQ(back["episodes"][1]["info"]["difficulty"], "hard");
  EXPECT_EQ(back["episodes"][1]["goals"][0]["room"], "kitchen");
  EXPECT_EQ(back["split_note"], "hand edited");
  EXPECT_EQ(back["episodes"][2]["instruction"]["instruction_text"], "walk forward");
  EXPECT_EQ(back["episodes"][1]["reference_path"], j["episodes"][1]["reference_path"]);
}

TEST(Vocabulary, TokenisationMatchesTheRealTokensAndCountsUnknowns) {
  auto d = LoadDataset(testing::R2RPath("val_unseen/val_unseen.json.gz"));
  ASSERT_TRUE(d.ok());
  int unknown = 0;
  for (const auto& e : d->episodes)
    ASSERT_EQ(d->vocab.Encode(e.instruction_text, 200, &unknown), e.instruction_tokens) << e.instruction_text;
  EXPECT_EQ(unknown, 39);  // as the real files hold <unk> (index 1) 39 times
  EXPECT_EQ((Vocabulary::Tokenize("Walk past the dog's bed, then STOP?")),
            (std::vector<std::string>{"walk", "past", "the", "dog", "'", "s", "bed", "then", "stop"}));
  EXPECT_EQ((Vocabulary::Tokenize("go up-stairs. turn left.")),
            (std::vector<std::string>{"go", "up-stairs", ".", "turn", "left", "."}));
  int unk = 0;
  EXPECT_EQ(d->vocab.Lookup("zzyzx", &unk), Vocabulary::kUnk);
  EXPECT_EQ(unk, 1);
  EXPECT_EQ(d->vocab.Lookup("walk", &unk), 2384);
  EXPECT_EQ(unk, 1);
  EXPECT_FALSE(Vocabulary::FromWords({"a", "b"}).ok());
  EXPECT_FALSE(Vocabulary::FromWords({"<pad>", "<unk>", "x", "x"}).ok());
}

TEST(Embeddings, GloveRowsInVocabularyOrder) {
  auto e = LoadEmbeddings(testing::R2RPath("embeddings.json.gz"), 2504);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->rows, 2504);
  EXPECT_EQ(e->dim, 50);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(e->values[k], 0.0f);  // <pad>
  EXPECT_FLOAT_EQ(e->values[50], 0.09094006568193436f);
  auto wrong = LoadEmbeddings(testing::R2RPath("embeddings.json.gz"), 100);
  EXPECT_NE(wrong.status().message().find("2504 rows"), std::string::npos);
}

TEST(DatasetIo, BadFilesGiveOneClearError) {
  // Each error names the file and what is wrong with it.
  auto says = [](const core::Status& st, const std::string& file, const std::string& what) {
    return st.message().find(file) != std::string::npos && st.message().find(what) != std::string::npos;
  };
  auto missing = LoadDataset(Temp("none.json.gz").string());
  EXPECT_EQ(missing.status().code(), core::StatusCode::kNotFound);
  EXPECT_TRUE(says(missing.status(), "none.json.gz", "cannot open")) << missing.status().ToString();
  // Truncated gzip.
  std::string gz = *core::ReadFile(testing::R2RPath("val_seen/val_seen.json.gz"));
  std::string trunc = Temp("trunc.json.gz").string();
  std::ofstream(trunc, std::ios::binary) << gz.substr(0, gz.size() / 2);
  auto t = LoadDataset(trunc);
  EXPECT_EQ(t.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(t.status().message().find("truncated"), std::string::npos) << t.status().ToString();
  // Damaged gzip.
  std::string bad = gz;
  for (size_t i = 100; i < 200; ++i) bad[i] = static_cast<char>(bad[i] ^ 0xff);
  std::string dam = Temp("damaged.json.gz").string();
  std::ofstream(dam, std::ios::binary) << bad;
  auto d = LoadDataset(dam);
  EXPECT_EQ(d.status().code(), core::StatusCode::kCorruption);
  EXPECT_TRUE(says(d.status(), "damaged.json.gz", "gzip data is damaged")) << d.status().ToString();
  auto write = [&](const std::string& name, const std::string& text) {
    std::string p = Temp(name).string();
    std::ofstream(p) << text;
    return p;
  };
  auto nj = LoadDataset(write("notjson.json", "{episodes: ["));
  EXPECT_EQ(nj.status().code(), core::StatusCode::kCorruption);
  EXPECT_TRUE(says(nj.status(), "notjson.json", "not valid JSON")) << nj.status().ToString();
  json j = json::parse(testing::ReadGzip(testing::R2RPath("val_seen/val_seen.json.gz")));
  j["episodes"].erase(j["episodes"].begin() + 2, j["episodes"].end());
  json no_goal = j;
  no_goal["episodes"][1].erase("goals");
  auto ng = LoadDataset(write("nogoal.json", no_goal.dump()));
  EXPECT_NE(ng.status().message().find("episode_id 2"), std::string::npos) << ng.status().ToString();
  EXPECT_NE(ng.status().message().find("'goals'"), std::string::npos);
  json bad_pos = j;
  bad_pos["episodes"][0]["start_position"] = {1.0, "x", 2.0};
  auto bp = LoadDataset(write("badpos.json", bad_pos.dump()));
  EXPECT_NE(bp.status().message().find("start_position[1]"), std::string::npos) << bp.status().ToString();
  json bad_tok = j;
  bad_tok["episodes"][0]["instruction"]["instruction_tokens"][0] = 99999;
  auto bt = LoadDataset(write("badtok.json", bad_tok.dump()));
  EXPECT_NE(bt.status().message().find("token id 99999"), std::string::npos) << bt.status().ToString();
  json bad_rot = j;
  bad_rot["episodes"][0]["start_rotation"] = {0.0, 0.0, 0.0, 3.0};
  EXPECT_NE(LoadDataset(write("badrot.json", bad_rot.dump())).status().message().find("norm 3"), std::string::npos);
  auto gt = LoadGroundTruth(write("badgt.json", R"({"1": {"locations": [[0,0,0]], "actions": [7]}})"));
  EXPECT_EQ(gt.status().code(), core::StatusCode::kCorruption);
  EXPECT_TRUE(says(gt.status(), "badgt.json", "action 7 is not one of 0..3")) << gt.status().ToString();
}

// Found by tests/fuzz (dataset_fuzz): a sub-instruction whose text or waypoint had
// another type threw nlohmann's type_error out of LoadDataset (std::terminate in every
// caller); a coordinate beyond float range loaded as infinity; integers beyond int range
// were read modulo 2^32 (token 2^32 + 5 as 5, action 2^32 as STOP).
TEST(DatasetIo, ValuesOfTheWrongTypeOrRangeAreErrors) {
  auto write = [&](const std::string& name, const std::string& text) {
    std::string p = Temp(name).string();
    std::ofstream(p) << text;
    return p;
  };
  const json good = json::parse(R"({"episodes": [{"episode_id": 1, "scene_id": "s.glb",
      "start_position": [0, 0, 0], "start_rotation": [0, 0, 0, 1], "goals": [{"position": [1, 0, 1]}],
      "reference_path": [[0, 0, 0], [1, 0, 1]],
      "instruction": {"instruction_text": "go", "instruction_tokens": [2, 0]},
      "sub_instructions": [{"text": "go", "start_waypoint": 0, "end_waypoint": 1}]}],
      "instruction_vocab": {"word_list": ["<pad>", "<unk>", "go"]}})");
  ASSERT_TRUE(LoadDataset(write("good.json", good.dump())).ok());
  auto load = [&](const char* name, const json::json_pointer& at, const json& value) {
    json j = good;
    j[at] = value;
    return LoadDataset(write(name, j.dump())).status();
  };
  const json::json_pointer sub("/episodes/0/sub_instructions");
  for (const json& text : {json(5), json(nullptr), json::array()}) {
    auto st = load("subtext.json", sub / std::size_t{0} / "text", text);
    EXPECT_NE(st.message().find("needs a string text and integer waypoints"), std::string::npos) << st.ToString();
  }
  EXPECT_FALSE(load("subwp.json", sub / std::size_t{0} / "end_waypoint", "1").ok());
  EXPECT_FALSE(load("subwp2.json", sub / std::size_t{0} / "end_waypoint", 1.5).ok());
  EXPECT_NE(load("subs.json", sub, json::object()).message().find("must be a list"), std::string::npos);
  auto far = load("far.json", json::json_pointer("/episodes/0/start_position/1"), 1e300);
  EXPECT_NE(far.message().find("not finite as a 32-bit float"), std::string::npos) << far.ToString();
  auto tok =
      load("widetok.json", json::json_pointer("/episodes/0/instruction/instruction_tokens/0"), (uint64_t{1} << 32) + 2);
  EXPECT_NE(tok.message().find("is not an integer"), std::string::npos) << tok.ToString();
  auto gt = LoadGroundTruth(write("widegt.json", R"({"1": {"locations": [[0,0,0]], "actions": [4294967296]}})"));
  EXPECT_NE(gt.status().message().find("action 4294967296"), std::string::npos) << gt.status().ToString();
}

}  // namespace
}  // namespace law::episodes
