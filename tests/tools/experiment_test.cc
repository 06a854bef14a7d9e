// The experiment engine (law_experiment) without an experiment on disk: the
// presets, the pre-registration's reading, checking and refusals, and the
// power estimate from a pilot's pairing.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/core/fileio.h"
#include "tools/experiment_analysis.h"
#include "tools/experiment_pack.h"
#include "tools/experiment_presets.h"
#include "tools/experiment_summary.h"
#include "tools/json_fields.h"
#include "tools/preregistration.h"

namespace law::tools::experiment {
namespace {

namespace fs = std::filesystem;

nlohmann::json Registration() {
  return {{"experiment", "law-vs-goal"},
          {"registered", "2026-12-24"},
          {"commit", "abc1234"},
          {"preset", "wide-stop"},
          {"config", "configs/experiment/wide-stop.yaml"},
          {"config_settings", {"seed: 1", "dagger: {iterations: 6}"}},
          {"seeds", {{"main", {1, 2, 3}}, {"ablation", {1}}}},
          {"test_split", {{"dataset", "benchmark"}, {"houses", 100}, {"episodes_per_house", 20}, {"test_seed", 0}}},
          {"selection", {{"split", "val_seen"}, {"episodes", 800}}},
          {"analysis",
           {{"a", "goal"},
            {"b", "law-pano"},
            {"primary_metrics", {"success", "ndtw", "waypoint_accuracy"}},
            {"alpha", 0.05},
            {"resamples", 10000},
            {"bootstrap_seed", 1}}},
          {"power", {{"sr_difference", 0.04}}}};
}

class PreregistrationFile : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (fs::temp_directory_path() / ("law_prereg_" + std::to_string(::getpid()) + ".json")).string();
  }
  void TearDown() override { fs::remove(path_); }
  core::Result<Preregistration> Load(const nlohmann::json& j) {
    EXPECT_TRUE(core::WriteFileAtomic(path_, j.dump()).ok());
    return LoadPreregistration(path_);
  }
  std::string path_;
};

TEST_F(PreregistrationFile, ReadsEveryField) {
  auto p = Load(Registration());
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->commit, "abc1234");
  EXPECT_EQ(p->seeds.at("main"), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(p->test.houses, 100);
  EXPECT_EQ(p->selection.episodes, 800);
  EXPECT_EQ(p->primary_metrics.size(), 3u);
  EXPECT_DOUBLE_EQ(p->power_sr_difference, 0.04);
  EXPECT_TRUE(p->Registers("benchmark", "goal", 2));
  EXPECT_TRUE(p->Registers("benchmark", "law-4", 1));
  EXPECT_FALSE(p->Registers("benchmark", "law-step", 2));  // the ablation registers seed 1 only
  EXPECT_FALSE(p->Registers("r2r-like", "goal", 1));       // no r2r-like part
}

TEST_F(PreregistrationFile, RefusesWhatIsMissingOrOutOfRangeNamingTheField) {
  struct Case {
    std::string what;
    std::function<void(nlohmann::json&)> change;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"no commit", [](auto& j) { j.erase("commit"); }, "missing field 'commit'"},
      {"seed 0",
       [](auto& j) {
         j["seeds"]["main"] = {0, 1};
       },
       "seeds.main[0]: expected a seed from 1 to 1000000"},
      {"a seed twice",
       [](auto& j) {
         j["seeds"]["main"] = {2, 2};
       },
       "seed 2 twice"},
      {"an unknown part", [](auto& j) { j["seeds"]["extra"] = {1}; }, "unknown part 'extra'"},
      {"selection on the test split", [](auto& j) { j["selection"]["split"] = "test"; }, "not the test split"},
      {"an unknown metric",
       [](auto& j) {
         j["analysis"]["primary_metrics"] = {"success", "speed"};
       },
       "unknown metric 'speed'"},
      {"alpha 1", [](auto& j) { j["analysis"]["alpha"] = 1.0; }, "alpha 1 is not in (0, 1)"},
      {"no houses", [](auto& j) { j["test_split"]["houses"] = 0; }, "test_split: 0 houses"},
      {"settings not strings", [](auto& j) { j["config_settings"] = {1}; }, "config_settings[0]: expected a string"},
  };
  for (const auto& c : cases) {
    nlohmann::json j = Registration();
    c.change(j);
    auto p = Load(j);
    ASSERT_FALSE(p.ok()) << c.what;
    EXPECT_NE(p.status().message().find(c.message), std::string::npos) << c.what << ": " << p.status().ToString();
    EXPECT_NE(p.status().message().find(path_), std::string::npos) << c.what << ": the file is named";
  }
}

TEST_F(PreregistrationFile, DifferencesNameThePresetTheConfigAndUnregisteredRuns) {
  auto p = Load(Registration());
  ASSERT_TRUE(p.ok());
  CallOfExperiment call;
  call.preset = "wide-stop";
  call.config_text = "# a comment, not a setting\nseed: 1\n\n  # indented comment\ndagger: {iterations: 6}\n";
  call.runs = {{"benchmark", "goal", 1}, {"benchmark", "law-pano", 3}, {"benchmark", "law-2", 1}};
  EXPECT_TRUE(DifferencesFrom(*p, call).empty());
  call.preset = "wide";
  call.config_text = "seed: 2\ndagger: {iterations: 6}\n";
  call.runs.push_back({"benchmark", "goal", 4});
  const auto d = DifferencesFrom(*p, call);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0], "preset 'wide', registered 'wide-stop'");
  EXPECT_EQ(d[1], "config setting 1: 'seed: 2', registered 'seed: 1'");
  EXPECT_EQ(d[2], "run benchmark/goal/seed4 is not registered");
  EXPECT_EQ(ConfigSettings("a: 1\n# b\n \nc: 2"), (std::vector<std::string>{"a: 1", "c: 2"}));
}

// The power estimate on a pilot whose differences are known: 2 seeds x 4 houses x
// 2 episodes, differences a pure house effect (+1 in two houses, 0 in the others).
TEST(Power, APilotsComponentsGiveTheDesignsStandardError) {
  Pairing p;
  p.seeds = {1, 2};
  std::map<std::string, std::string> house_of;
  p.per_seed.resize(2);
  for (int h = 0; h < 4; ++h)
    for (int e = 0; e < 2; ++e) {
      const std::string id = fmt::format("{}", h * 2 + e);
      house_of[id] = fmt::format("house_{}", h);
      PairedEpisode ep;
      ep.episode_id = id;
      p.episodes.push_back(ep);
      for (auto& s : p.per_seed) {
        MetricValues v{};
        v[static_cast<int>(Metric::kSr)] = h < 2 ? 1.0 : 0.0;
        s[id] = v;
      }
    }
  PowerDesign design;
  design.seeds = 10;
  design.houses = 100;
  design.episodes_per_house = 20;
  const PowerEstimate e = EstimatePower(p, Metric::kSr, house_of, design, 500, 1);
  EXPECT_DOUBLE_EQ(e.pilot_difference, 0.5);
  EXPECT_DOUBLE_EQ(e.components.cluster, 1.0 / 3.0);  // the sample variance of 1, 1, 0, 0
  EXPECT_DOUBLE_EQ(e.components.seed, 0);
  EXPECT_DOUBLE_EQ(e.components.episode, 0);
  EXPECT_DOUBLE_EQ(e.pilot_houses, 4);
  EXPECT_DOUBLE_EQ(e.se_design, std::sqrt(1.0 / 3.0 / 100));
  EXPECT_GT(e.se_design_bootstrap, 0);
  EXPECT_GT(e.mde_holm, e.mde);  // a stricter level needs a larger difference
}

// The shipped presets: each loads, names a config that exists, and says what
// the experiment script said before they moved into YAML.
TEST(Presets, TheShippedPresetsLoadAndNameTheirConfigs) {
  const std::string file = std::string(LAW_SOURCE_DIR) + "/configs/experiment/presets.yaml";
  auto all = LoadPresets(file);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  std::vector<std::string> names;
  for (const auto& [n, p] : *all) {
    names.push_back(n);
    EXPECT_TRUE(fs::exists(std::string(LAW_SOURCE_DIR) + "/" + p.config)) << n << ": " << p.config;
  }
  EXPECT_EQ(names,
            (std::vector<std::string>{"four-hour", "hour", "paper", "smoke", "wide", "wide-stop", "wide-stop-la"}));
  const Preset& smoke = all->at("smoke");
  EXPECT_EQ(smoke.GenFlags(),
            (std::vector<std::string>{"--houses", "2", "--val-unseen-houses", "1", "--episodes-per-house", "8",
                                      "--val-episodes-per-house", "6", "--two-floor-every", "0"}));
  EXPECT_EQ(smoke.PretrainFlags(), (std::vector<std::string>{"--frames", "200", "--epochs", "1"}));
  EXPECT_EQ(smoke.select, 6);
  EXPECT_EQ(smoke.seeds, "2");
  EXPECT_EQ(smoke.parts, (std::vector<std::string>{"main"}));
  EXPECT_EQ(smoke.pack, "");
  const Preset& ws = all->at("wide-stop");
  EXPECT_EQ(ws.GenFlags(), (std::vector<std::string>{"--houses", "80", "--val-unseen-houses", "20",
                                                     "--episodes-per-house", "50", "--val-episodes-per-house", "20"}));
  EXPECT_EQ(ws.select, 800);
  EXPECT_EQ(ws.parts, (std::vector<std::string>{"main", "ablation", "r2r-like"}));
  EXPECT_EQ(ws.pack, "docs/results/wide-stop");
  EXPECT_TRUE(all->at("hour").PretrainFlags().empty());  // random encoders
}

// What bash makes of the assignments is the preset (a value with a quote in it too).
TEST(Presets, ShellAssignmentsAreThePresetInBash) {
  Preset p;
  p.name = "x";
  p.config = "configs/it's.yaml";
  p.dataset = {3, 1, 4, 2, std::nullopt};
  p.select = 9;
  p.seeds = "2-4";
  p.parts = {"main", "r2r-like"};
  const std::string script = ShellAssignments(p) +
                             "printf '%s|' \"$CONFIG\" \"${GEN[*]}\" \"${#PRETRAIN[@]}\" \"$SELECT\" \"$PRESET_SEEDS\" "
                             "\"$PRESET_PARTS\" \"$PRESET_PACK\"\n";
  const std::string path = (fs::temp_directory_path() / ("law_preset_" + std::to_string(::getpid()) + ".sh")).string();
  ASSERT_TRUE(core::WriteFileAtomic(path, script).ok());
  FILE* f = ::popen(("bash " + path).c_str(), "r");
  ASSERT_NE(f, nullptr);
  char buf[512] = {};
  const size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  ::pclose(f);
  fs::remove(path);
  EXPECT_EQ(
      std::string(buf, n),
      "configs/it's.yaml|--houses 3 --val-unseen-houses 1 --episodes-per-house 4 --val-episodes-per-house 2|0|9|2-4|"
      "main,r2r-like||");
}

// Each kind of mistake in a presets file is one error naming the file, the
// preset, the field and the value.
TEST(Presets, ABadPresetIsOneErrorNamingFieldAndValue) {
  const std::string path =
      (fs::temp_directory_path() / ("law_presets_" + std::to_string(::getpid()) + ".yaml")).string();
  const std::string good =
      "config: c.yaml\ndataset: {houses: 2, val_unseen_houses: 1, episodes_per_house: 8, val_episodes_per_house: 6}\n"
      "select: 6\nseeds: \"2\"\nparts: [main]\n";
  auto error_of = [&](const std::string& text) {
    EXPECT_TRUE(core::WriteFileAtomic(path, text).ok());
    auto r = LoadPresets(path);
    return r.ok() ? std::string("(loaded)") : r.status().message();
  };
  auto indent = [](std::string t) {
    std::string out = "  ";
    for (char c : t) out += c == '\n' ? std::string("\n  ") : std::string(1, c);
    return out;
  };
  EXPECT_EQ(error_of("p:\n" + indent(good)), "(loaded)");
  for (const auto& [text, want] : std::vector<std::pair<std::string, std::string>>{
           {good + "selct: 5\n", "preset p: unknown field 'selct'"},
           {"config: c.yaml\nselect: 6\nseeds: \"2\"\nparts: [main]\n", "preset p: missing field 'dataset'"},
           {good + "pretrain: {frames: 10, epochs: 0}\n", "preset p: pretrain: epochs: 0 must be > 0"},
           {good + "pretrain: {frames: ten, epochs: 1}\n", "preset p: pretrain: frames: 'ten' is not a whole number"},
           {"config: c.yaml\ndataset: {houses: 2, val_unseen_houses: 1, episodes_per_house: 8, val_episodes_per_house: "
            "6, "
            "floors: 2}\nselect: 6\nseeds: \"2\"\nparts: [main]\n",
            "preset p: dataset: unknown field 'floors'"},
           {"config: c.yaml\ndataset: {houses: 2, val_unseen_houses: 1, episodes_per_house: 8, val_episodes_per_house: "
            "6}\n"
            "select: 6\nseeds: \"2\"\nparts: [main, extra]\n",
            "preset p: parts: unknown part 'extra'"},
           {"config: c.yaml\ndataset: {houses: 2, val_unseen_houses: 1, episodes_per_house: 8, val_episodes_per_house: "
            "6}\n"
            "select: 6\nseeds: \"0\"\nparts: [main]\n",
            "preset p: seeds: '0' is not N or A-B"},
       }) {
    const std::string e = error_of("p:\n" + indent(text));
    EXPECT_NE(e.find(path + ": " + want), std::string::npos) << e << "\nwanted: " << want;
  }
  EXPECT_NE(error_of("p: [unclosed\n").find("not valid YAML"), std::string::npos);
  EXPECT_TRUE(core::WriteFileAtomic(path, "p:\n" + indent(good)).ok());
  auto missing = LoadPreset(path, "q");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no preset 'q' (presets: p)"), std::string::npos)
      << missing.status().ToString();
  fs::remove(path);
}

void Put(const fs::path& out, const std::string& rel, const std::string& text) {
  fs::create_directories((out / rel).parent_path());
  ASSERT_TRUE(core::WriteFileAtomic((out / rel).string(), text).ok()) << rel;
}

// An experiment directory as the experiment script leaves it, with one run of
// the benchmark dataset, and the call that writes its summary.json.
SummaryCall MakeExperiment(const fs::path& out, const std::string& supervision, const std::string& commit = "abc") {
  fs::remove_all(out);
  const std::string empty_results = R"({"episodes": []})";
  Put(out, "config.yaml", "# a comment\nseed: 1\n\ndagger: {iterations: 2}\n");
  Put(out, "datasets/benchmark/generation.json",
      R"({"preset": "benchmark", "generator": {"houses": 2, "sizes": [1, 2]}})");
  Put(out, "datasets/benchmark/stats-train.json", "{}");
  Put(out, "datasets/benchmark/stats-val_seen.json", "{}");
  Put(out, "datasets/benchmark/oracle-settings", "stop_radius 1.5 lookahead 0.5\n");
  Put(out, "datasets/benchmark/pretrain_wall_s", "12.5\n");
  for (const char* o : {"goal", "law-pano", "law-step"})
    for (const char* split : {"val_seen", "val_unseen"})
      Put(out, fmt::format("datasets/benchmark/oracle-{}-{}.json", o, split), empty_results);
  const std::string rd = "runs/benchmark-" + supervision + "-s1";
  Put(out, rd + "/eval/ckpt-000002/val_unseen.json", empty_results);
  Put(out, rd + "/eval/ckpt-000002/val_seen.json", empty_results);
  Put(out, rd + "/select/ckpt-000002.json", empty_results);
  Put(out, rd + "/select/ckpt-000001.json", empty_results);
  Put(out, rd + "/selected_iteration", "2\n");
  Put(out, rd + "/train_wall_s", "30\n");
  Put(out, rd + "/metrics/learner.jsonl",
      "{\"t\": 1.5, \"phase\": \"collect\", \"stored\": 4, \"rss_mb\": 200, \"ingest_steps_per_s\": 10.25}\n");
  Put(out, "commands", "first call\n\n  second call  \n");
  Put(out, "test_looks.jsonl", "");
  SummaryCall call;
  call.out = out.string();
  call.preset = "smoke";
  call.commit = commit;
  call.started = "2026-12-24T11:00:00Z-" + supervision;
  call.wall_s = 83;
  call.command = "not used: OUT/commands exists";
  call.gen = "--houses 2";
  call.select = 6;
  call.runs = {{"benchmark", supervision, 1}};
  return call;
}

fs::path TempDir(const std::string& name) {
  return fs::temp_directory_path() / ("law_" + name + "_" + std::to_string(::getpid()));
}

// summary.json from an experiment directory: what each file there becomes,
// checked against the files made here.
TEST(Summary, NamesWhatTheDirectoryHolds) {
  const fs::path out = TempDir("summary");
  SummaryCall call = MakeExperiment(out, "goal");
  call.commit = "abc, then def";
  const std::string rd = "runs/benchmark-goal-s1";
  ASSERT_TRUE(WriteSummary(call).ok());
  auto text = core::ReadFile((out / "summary.json").string());
  ASSERT_TRUE(text.ok());
  const auto j = nlohmann::json::parse(*text);
  EXPECT_EQ(j["preset"], "smoke");
  EXPECT_EQ(j["commit"], "abc, then def");
  EXPECT_EQ(j["wall_s"], 83.0);
  EXPECT_EQ(j["commands"], nlohmann::json({"first call", "second call"}));
  EXPECT_EQ(j["test_looks"], "test_looks.jsonl");
  EXPECT_FALSE(j.contains("preregistration"));
  ASSERT_EQ(j["datasets"].size(), 1u);
  const auto& d = j["datasets"][0];
  EXPECT_EQ(d["gen_command"], "law dataset gen --out datasets/benchmark --preset benchmark --seed 0 --houses 2");
  EXPECT_EQ(d["description"], R"(benchmark preset ({"houses": 2, "sizes": [1, 2]}))");
  EXPECT_EQ(d["r2r_like"], false);
  EXPECT_EQ(d["pretrain_wall_s"], 12.5);
  EXPECT_EQ(d["stats"], nlohmann::json({{"train", "datasets/benchmark/stats-train.json"},
                                        {"val_seen", "datasets/benchmark/stats-val_seen.json"}}));
  EXPECT_EQ(d["oracle_settings"], nlohmann::json({{"stop_radius", 1.5}, {"lookahead", 0.5}}));
  EXPECT_EQ(d["oracles"].size(), 6u);
  ASSERT_EQ(j["runs"].size(), 1u);
  const auto& r = j["runs"][0];
  EXPECT_EQ(r["name"], "benchmark/goal/seed1");
  EXPECT_EQ(r["metrics"], rd + "/metrics/learner.jsonl");
  EXPECT_EQ(r["wall_s"], 30.0);
  EXPECT_TRUE(r["eval_wall_s"].is_null());
  ASSERT_EQ(r["evals"].size(), 2u);  // by path: val_seen before val_unseen
  EXPECT_EQ(r["evals"][0]["split"], "val_seen");
  EXPECT_EQ(r["evals"][0]["iteration"], 2);
  EXPECT_EQ(r["evals"][0]["checkpoint"], rd + "/checkpoints/ckpt-000002.law");
  EXPECT_EQ(r["evals"][1]["results"], rd + "/eval/ckpt-000002/val_unseen.json");
  const auto& sel = r["selection"];
  EXPECT_EQ(sel["episodes"], 6);
  EXPECT_EQ(sel["selected_iteration"], 2);
  ASSERT_EQ(sel["evals"].size(), 2u);
  EXPECT_EQ(sel["evals"][0]["iteration"], 1);
  EXPECT_EQ(sel["evals"][1]["results"], rd + "/select/ckpt-000002.json");
  // A stray directory among the evaluations is one error naming it, not a crash.
  fs::create_directories(out / rd / "eval" / "ckpt-old");
  auto stray = WriteSummary(call);
  ASSERT_FALSE(stray.ok());
  EXPECT_NE(stray.message().find("eval/ckpt-old: not a checkpoint's name (ckpt-NNNNNN)"), std::string::npos)
      << stray.ToString();
  fs::remove(out / rd / "eval" / "ckpt-old");
  // A dataset without its generation.json is one error naming the file.
  call.runs.push_back({"r2r-like", "goal", 1});
  auto st = WriteSummary(call);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("datasets/r2r-like/generation.json"), std::string::npos) << st.ToString();
  fs::remove_all(out);
}

// What ReadSummary reads is what WriteSummaryFile writes: read back and written
// again, the same bytes; a field of the wrong type is one error naming it.
TEST(Summary, ReadsBackWhatItWrote) {
  const fs::path out = TempDir("summary_rt");
  ASSERT_TRUE(WriteSummary(MakeExperiment(out, "goal")).ok());
  auto s = ReadSummary((out / "summary.json").string());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->datasets.at(0).oracle_stop_radius, 1.5);
  ASSERT_TRUE(s->runs.at(0).selection.has_value());
  EXPECT_EQ(s->runs[0].selection->selected_iteration, 2);
  EXPECT_EQ(s->runs[0].selection->evals.at(1).split, "");  // the selection names the split
  ASSERT_TRUE(WriteSummaryFile((out / "again.json").string(), *s).ok());
  EXPECT_EQ(*core::ReadFile((out / "summary.json").string()), *core::ReadFile((out / "again.json").string()));

  auto text = *core::ReadFile((out / "summary.json").string());
  text.replace(text.find("\"seed\": 1"), 9, "\"seed\": \"one\"");
  ASSERT_TRUE(core::WriteFileAtomic((out / "bad.json").string(), text).ok());
  auto bad = ReadSummary((out / "bad.json").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad.json: runs[0].seed: expected an integer, got \"one\""), std::string::npos)
      << bad.status().ToString();
  fs::remove_all(out);
}

// JSON as Python's json.dumps writes it (the strings are what Python 3.11 printed).
TEST(Pack, JsonIsWrittenAsPythonWroteIt) {
  using ojson = nlohmann::ordered_json;
  const ojson numbers = {1e-05,   0.0001, 100000.0,  1e16, 1234567890123456.0, 0.88377, -0.0,
                         1.5e300, 2.5e-7, 0.1 + 0.2, 3,    "\u00e9",           NAN};
  EXPECT_EQ(PythonJson(numbers, {.item = ",", .key = ":"}),
            R"([1e-05,0.0001,100000.0,1e+16,1234567890123456.0,0.88377,-0.0,1.5e+300,2.5e-07,)"
            R"(0.30000000000000004,3,"\u00e9",null])");
  const ojson nested = {{"a", {1, {{"b", ojson::array()}}}}, {"c", ojson::object()}, {"d", 2.0}};
  EXPECT_EQ(PythonJson(nested, {.indent = 1}),
            "{\n \"a\": [\n  1,\n  {\n   \"b\": []\n  }\n ],\n \"c\": {},\n \"d\": 2.0\n}");
  EXPECT_EQ(PythonJson(ojson{{"houses", 2}, {"x", {1.5, "y"}}}), R"({"houses": 2, "x": [1.5, "y"]})");
}

// A results file as the pack keeps it, against values worked out by hand.
TEST(Pack, ResultsKeepThePathNdtwUsedInMillimetres) {
  const std::string in = R"({"episodes": [{"actions": [1, 2, 0], "episode_id": "7",
      "metrics": {"ndtw": 0.123456789, "ne": null, "success": true, "tl": 3},
      "positions": [[0, 0, 0], [0.0, 0.0, 0.0], [0.0016, 0.2, -1.0], [0.0016, 0.2, -1.0], [1.2346, 0.2, -1.0],
                    [0.0016, 0.2, -1.0]]}]})";
  auto out = PackResults(in, "r.json");
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  // Repeats of the position before left out (not a return to an earlier one),
  // the first point, then differences, in mm.
  EXPECT_EQ(*out, R"({"episodes":[{"episode_id":"7","metrics":{"ndtw":0.12346,"ne":null,"success":true,"tl":3},)"
                  R"("path_mm":[0,0,0,2,200,-1000,1233,0,0,-1233,0,0]}]})");
  auto bad =
      PackResults(R"({"episodes": [{"episode_id": "7", "metrics": {}, "positions": [[0, 0, 0], [1, 2]]}]})", "r.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("r.json: episodes[0].positions[1]: expected [x, y, z], got [1,2]"),
            std::string::npos)
      << bad.status().ToString();
  EXPECT_FALSE(PackResults(R"({"runs": []})", "r.json").ok());
}

// Packing: what the pack holds, the calls merged, and what is refused (leaving
// the pack as it was).
TEST(Pack, MergesCallsOfOnePresetAndConfigAndRefusesTheRest) {
  const fs::path dir = TempDir("pack");
  fs::remove_all(dir);
  const fs::path pack = dir / "pack";
  ASSERT_TRUE(WriteSummary(MakeExperiment(dir / "exp1", "goal", "abc")).ok());
  ASSERT_TRUE(PackExperiment((dir / "exp1").string(), pack.string() + "/", false).ok());
  auto s = ReadSummary((pack / "summary.json").string());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->positions, "path_mm");
  EXPECT_EQ(s->derived, "derived.json");
  EXPECT_EQ(s->datasets.at(0).data_dir, fs::absolute(dir / "exp1" / "datasets" / "benchmark").string());
  EXPECT_TRUE(fs::is_regular_file(pack / "datasets/benchmark/stats-val_seen.json"));
  EXPECT_TRUE(fs::is_regular_file(pack / "config.yaml"));
  EXPECT_EQ(s->datasets[0].oracles.at(5).results, "datasets/benchmark/oracle-law-step-val_unseen.json.gz");
  const auto& run = s->runs.at(0);
  EXPECT_EQ(run.evals.at(0).results, "runs/benchmark-goal-s1/eval/ckpt-000002/val_seen.json.gz");
  EXPECT_EQ(run.selection->evals.at(0).results, "runs/benchmark-goal-s1/select/ckpt-000001.json.gz");
  EXPECT_EQ(run.made_by, "2026-12-24T11:00:00Z-goal");
  ASSERT_EQ(run.metrics, "runs/benchmark-goal-s1/metrics/learner.jsonl.gz");
  EXPECT_EQ(*core::ReadMaybeGzip((pack / run.metrics).string()),
            "{\"t\":1.5,\"phase\":\"collect\",\"stored\":4,\"ingest_steps_per_s\":10.25}\n");
  EXPECT_EQ(*core::ReadMaybeGzip((pack / run.evals[0].results).string()), "{\"episodes\":[]}");
  EXPECT_EQ(s->test_looks, "test_looks.jsonl");
  EXPECT_TRUE(fs::is_regular_file(pack / "test_looks.jsonl"));
  ASSERT_EQ(s->calls.size(), 1u);

  auto digest = [&] {
    std::string all;
    for (const auto& e : fs::recursive_directory_iterator(pack))
      if (e.is_regular_file()) all += e.path().string() + "\n" + *core::ReadMaybeGzip(e.path().string());
    return all;
  };
  const std::string before = digest();
  // Another call's run, without --merge: refused, naming the run it would drop.
  SummaryCall second = MakeExperiment(dir / "exp2", "law-pano", "def");
  second.wall_s = 17;
  ASSERT_TRUE(WriteSummary(second).ok());
  auto st = PackExperiment((dir / "exp2").string(), pack.string(), false);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("holds 1 run(s) of this preset and config that " + (dir / "exp2").string() +
                              " does not (benchmark/goal/seed1); pass --merge"),
            std::string::npos)
      << st.ToString();
  EXPECT_EQ(digest(), before);
  EXPECT_FALSE(fs::exists(pack.string() + ".new"));
  // Another config, merged: refused, naming it.
  Put(dir / "exp2", "config.yaml", "seed: 2\n");
  st = PackExperiment((dir / "exp2").string(), pack.string(), true);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("config.yaml differs from"), std::string::npos) << st.ToString();
  EXPECT_EQ(digest(), before);
  // The same config (comments and blank lines aside), merged: both calls' runs.
  Put(dir / "exp2", "config.yaml", "seed: 1\ndagger: {iterations: 2}\n# another comment\n");
  st = PackExperiment((dir / "exp2").string(), pack.string(), true);
  ASSERT_TRUE(st.ok()) << st.ToString();
  s = ReadSummary((pack / "summary.json").string());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->runs.size(), 2u);
  EXPECT_EQ(s->runs[0].supervision, "goal");  // the script's order of parts
  EXPECT_EQ(s->runs[1].supervision, "law-pano");
  EXPECT_EQ(s->runs[0].made_by, "2026-12-24T11:00:00Z-goal");
  EXPECT_EQ(s->runs[1].made_by, "2026-12-24T11:00:00Z-law-pano");
  EXPECT_TRUE(fs::is_regular_file(pack / s->runs[0].evals.at(0).results));
  ASSERT_EQ(s->calls.size(), 2u);
  EXPECT_EQ(s->commit, "abc, then def");
  EXPECT_EQ(s->started, "2026-12-24T11:00:00Z-goal");
  EXPECT_EQ(s->wall_s, 83 + 17);
  EXPECT_EQ(s->commands.size(), 4u);
  // A pack of another preset is not merged into.
  SummaryCall other = MakeExperiment(dir / "exp3", "law-step");
  other.preset = "wide";
  ASSERT_TRUE(WriteSummary(other).ok());
  st = PackExperiment((dir / "exp3").string(), pack.string(), true);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("holds the smoke preset's results, not wide's"), std::string::npos) << st.ToString();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace law::tools::experiment
