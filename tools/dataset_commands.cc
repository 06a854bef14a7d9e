// `law dataset gen|stats`, `law episode show`, `law eval-oracle`.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "common/core/fileio.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "common/datagen/generator.h"
#include "common/eval/evaluator.h"
#include "common/image/canvas.h"
#include "common/metrics/metrics.h"
#include "common/oracle/oracle.h"
#include "common/viz/topdown_map.h"
#include "tools/commands.h"

namespace law::tools {
namespace {

namespace fs = std::filesystem;
using core::Result;
using core::Status;

std::string DefaultVocabPath() {
  // The R2R vocabulary shipped beside the project (../shared/data), from the binary's location.
  fs::path exe = fs::canonical("/proc/self/exe");
  return (exe.parent_path().parent_path().parent_path().parent_path() /
          "shared/data/r2r_vlnce_v1-3/val_seen/val_seen.json.gz")
      .string();
}

// ---- dataset gen -----------------------------------------------------------

struct GenArgs {
  datagen::DatasetOptions o;
  std::string preset = "benchmark";
  float detour_share = -1;   // < 0: the preset's
  std::string min_progress;  // empty: the preset's
};

Status RunDatasetGen(GenArgs a) {
  if (a.o.vocab_path.empty()) a.o.vocab_path = DefaultVocabPath();
  LAW_RETURN_IF_ERROR(datagen::ApplyPreset(a.preset, &a.o.generator));
  if (a.detour_share >= 0) a.o.generator.detour_share = a.detour_share;
  if (a.min_progress == "off") {
    a.o.generator.min_progress = -INFINITY;
  } else if (!a.min_progress.empty()) {
    char* end = nullptr;
    const float v = std::strtof(a.min_progress.c_str(), &end);
    if (end == a.min_progress.c_str() || *end != '\0' || !std::isfinite(v))
      return Status::InvalidArgument("--min-progress: expected metres or 'off', got '{}'", a.min_progress);
    a.o.generator.min_progress = v;
  }
  const std::string gen_path = a.o.out_dir + "/generation.json";
  nlohmann::json before;  // --test-only: the dataset's own generation record, which the test split joins
  if (a.o.test_only) {
    LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(gen_path));
    before = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!before.is_object() || !before.contains("preset") || !before.contains("houses"))
      return Status::Corruption("{}: not a dataset's generation record (law dataset gen writes one)", gen_path);
    if (before.value("preset", "") != a.preset)
      return Status::InvalidArgument("--test-only: {} is a '{}' dataset, the test split would be '{}' (--preset)",
                                     a.o.out_dir, before.value("preset", ""), a.preset);
    // The other splits' sizes (their episode ids come first) and the val_unseen settings the test split takes.
    a.o.houses = before.value("houses", 0);
    a.o.val_unseen_houses = before.value("val_unseen_houses", 0);
    a.o.episodes_per_house = before.value("episodes_per_house", 0);
    a.o.val_episodes_per_house = before.value("val_episodes_per_house", 0);
    a.o.two_floor_every = before.value("two_floor_every", a.o.two_floor_every);
  }
  const int total = (a.o.test_only ? 0 : a.o.houses + a.o.val_unseen_houses) + a.o.test_houses;
  core::Progress progress("dataset gen", static_cast<uint64_t>(total), "houses");
  LAW_ASSIGN_OR_RETURN(auto sum, datagen::GenerateDataset(a.o, [&](int, int) { progress.Add(); }));
  progress.Finish();
  const int n = sum.episodes[0] + sum.episodes[1] + sum.episodes[2] + sum.episodes[3];
  const auto& g = a.o.generator;
  const std::string test = sum.episodes[3] ? fmt::format(", test {}", sum.episodes[3]) : "";
  std::printf(
      "wrote %s (%s): train %d, val_seen %d, val_unseen %d%s episodes; %d detours; %.1f%% with nDTW(shortest, step) "
      "< 0.8; %d unknown tokens\n",
      a.o.out_dir.c_str(), a.preset.c_str(), sum.episodes[0], sum.episodes[1], sum.episodes[2], test.c_str(),
      sum.detours, n ? 100.0 * sum.below_08 / n : 0.0, sum.unknown_tokens);
  if (!g.validate_law)
    std::printf("LAW oracles as agents stray (no success, or nDTW < %.2f) on: pano %d (%.1f%%), step %d (%.1f%%)\n",
                g.validate_min_ndtw, sum.pano_strays, n ? 100.0 * sum.pano_strays / n : 0.0, sum.step_strays,
                n ? 100.0 * sum.step_strays / n : 0.0);
  // What was generated and how, for the experiments that read the dataset. A
  // float as its shortest decimal (0.35, not 0.3499999940395355).
  auto num = [](float f) { return nlohmann::json(std::stod(fmt::format("{}", f))); };
  nlohmann::json j = {
      {"preset", a.preset},
      {"seed", a.o.seed},
      {"houses", a.o.houses},
      {"val_unseen_houses", a.o.val_unseen_houses},
      {"episodes_per_house", a.o.episodes_per_house},
      {"val_episodes_per_house", a.o.val_episodes_per_house},
      {"two_floor_every", a.o.two_floor_every},
      {"generator",
       {{"detour_share", num(g.detour_share)},
        {"detour_max_ndtw", num(g.detour_max_ndtw)},
        {"shortest_min_ndtw", num(g.shortest_min_ndtw)},
        {"min_progress", std::isfinite(g.min_progress) ? num(g.min_progress) : nlohmann::json("off")},
        {"law_filter", g.validate_law},
        {"law_min_ndtw", num(g.validate_min_ndtw)}}},
      {"episodes", {{"train", sum.episodes[0]}, {"val_seen", sum.episodes[1]}, {"val_unseen", sum.episodes[2]}}},
      {"detours", sum.detours - sum.test_detours},
      {"ndtw_shortest_below_0_8", sum.below_08 - sum.test_below_08},
      {"ndtw_shortest_below_0_8_share",
       n > sum.episodes[3] ? static_cast<double>(sum.below_08 - sum.test_below_08) / (n - sum.episodes[3]) : 0.0},
      {"unknown_tokens", sum.unknown_tokens}};
  if (!g.validate_law) j["law_strays"] = {{"pano", sum.pano_strays}, {"step", sum.step_strays}};
  if (a.o.test_houses > 0) {
    // The test split's own record: house k of it from seed 2^63 + test_seed * 1000 + k.
    const uint64_t first = a.o.test_seed * datagen::kHousesPerSeed,
                   last = first + a.o.test_houses + sum.test_skipped.size() - 1;
    std::vector<uint64_t> skipped;  // too small for the routes: no scene, no episode
    for (int k : sum.test_skipped) skipped.push_back(first + static_cast<uint64_t>(k));
    const nlohmann::json test = {{"houses", a.o.test_houses},
                                 {"episodes_per_house", sum.episodes[3] / a.o.test_houses},
                                 {"test_seed", a.o.test_seed},
                                 {"house_seeds", fmt::format("2^63 + {} to 2^63 + {}", first, last)},
                                 {"scenes", fmt::format("test_house_{} to test_house_{}", first, last)},
                                 {"skipped", skipped},
                                 {"episodes", sum.episodes[3]},
                                 {"detours", sum.test_detours},
                                 {"ndtw_shortest_below_0_8", sum.test_below_08},
                                 {"generator", j["generator"]}};
    if (a.o.test_only) j = before;  // the other splits' record as it was
    j["test"] = test;
  }
  return core::WriteFileAtomic(gen_path, j.dump(1) + "\n");
}

// ---- dataset stats -----------------------------------------------------------

struct StatsArgs {
  std::string episodes, gt, scenes, plot;
  bool json = false;
};

Status DrawHistogram(const std::vector<int>& bins, const std::string& title, const std::string& path) {
  const int w = 640, h = 400, left = 60, bottom = 50, top = 40;
  image::Canvas c(w, h, {255, 255, 255});
  int maxv = std::max(1, *std::max_element(bins.begin(), bins.end()));
  const float bw = static_cast<float>(w - left - 20) / bins.size();
  for (size_t i = 0; i < bins.size(); ++i) {
    float x0 = left + i * bw + 2, x1 = left + (i + 1) * bw - 2;
    float y1 = static_cast<float>(h - bottom), y0 = y1 - (h - bottom - top) * static_cast<float>(bins[i]) / maxv;
    c.FillPolygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, i < 8 ? image::Rgb{220, 90, 60} : image::Rgb{70, 120, 200});
    c.Text({x0, y0 - 16}, std::to_string(bins[i]), 13, {0, 0, 0});
    c.Text({x0, static_cast<float>(h - bottom + 6)}, fmt::format("{:.1f}", i / 10.0), 13, {0, 0, 0});
  }
  c.Line({static_cast<float>(left), static_cast<float>(h - bottom)},
         {static_cast<float>(w - 10), static_cast<float>(h - bottom)}, 1.5f, {0, 0, 0});
  c.Text({static_cast<float>(left), 10}, title, 16, {0, 0, 0});
  c.Text({static_cast<float>(w / 2 - 110), static_cast<float>(h - 22)}, "nDTW(shortest path, step reference)", 14,
         {0, 0, 0});
  return image::WritePng(path, c.image());
}

Status RunStats(const StatsArgs& a) {
  LAW_ASSIGN_OR_RETURN(episodes::Dataset d, episodes::LoadDataset(a.episodes));
  std::set<std::string> scenes;
  double gsum = 0, gmin = INFINITY, gmax = -INFINITY, wsum = 0;
  int64_t unk = 0;
  for (const auto& ep : d.episodes) {
    scenes.insert(ep.scene_id);
    gsum += ep.geodesic_distance;
    gmin = std::min<double>(gmin, ep.geodesic_distance);
    gmax = std::max<double>(gmax, ep.geodesic_distance);
    wsum += ep.reference_path.size();
    unk += std::count(ep.instruction_tokens.begin(), ep.instruction_tokens.end(), episodes::Vocabulary::kUnk);
  }
  const double n = static_cast<double>(d.episodes.size());
  nlohmann::json j = {
      {"episodes", d.episodes.size()},  {"scenes", scenes.size()},        {"geodesic_mean", n ? gsum / n : 0.0},
      {"geodesic_min", n ? gmin : 0.0}, {"geodesic_max", n ? gmax : 0.0}, {"waypoints_mean", n ? wsum / n : 0.0},
      {"gt_locations_mean", nullptr},   {"vocab_size", d.vocab.size()},   {"unk_tokens", unk}};
  episodes::GroundTruthMap gt;
  if (!a.gt.empty()) {
    LAW_ASSIGN_OR_RETURN(gt, episodes::LoadGroundTruth(a.gt));
    double lsum = 0;
    int matched = 0;
    for (const auto& ep : d.episodes)
      if (auto it = gt.find(ep.episode_id); it != gt.end()) {
        lsum += it->second.locations.size();
        ++matched;
      }
    j["gt_locations_mean"] = matched ? lsum / matched : 0.0;
    j["gt_matched"] = matched;
  }
  std::vector<int> bins(10, 0);
  if (!a.scenes.empty()) {
    if (gt.empty()) return Status::InvalidArgument("the nDTW histogram needs --gt as well as --scenes");
    sim::WorldCache worlds(a.scenes);
    core::Progress progress("ndtw(shortest, step)", d.episodes.size(), "episodes");
    int failed = 0;
    for (const auto& ep : d.episodes) {
      auto it = gt.find(ep.episode_id);
      progress.Add();
      if (it == gt.end()) continue;
      LAW_ASSIGN_OR_RETURN(auto world, worlds.Get(ep.scene_id));
      auto v = datagen::ShortestPathNdtw(world, ep, it->second);
      if (!v.ok()) {
        ++failed;
        continue;
      }
      bins[std::min(9, static_cast<int>(*v * 10))]++;
    }
    progress.Finish();
    j["ndtw_shortest_step_histogram"] = bins;
    j["ndtw_below_0_8"] = std::accumulate(bins.begin(), bins.begin() + 8, 0);
    j["ndtw_failed"] = failed;
  }
  if (a.json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "episodes           %zu\nscenes             %zu\ngeodesic (m)       mean %.2f  min %.2f  max %.2f\n"
        "reference waypoints mean %.2f\n",
        d.episodes.size(), scenes.size(), j["geodesic_mean"].get<double>(), j["geodesic_min"].get<double>(),
        j["geodesic_max"].get<double>(), j["waypoints_mean"].get<double>());
    if (!j["gt_locations_mean"].is_null())
      std::printf("gt locations       mean %.2f\n", j["gt_locations_mean"].get<double>());
    std::printf("vocabulary         %d words\nunknown tokens     %lld\n", d.vocab.size(), static_cast<long long>(unk));
    if (!a.scenes.empty()) {
      std::printf("nDTW(shortest path, step reference):\n");
      int total = std::accumulate(bins.begin(), bins.end(), 0);
      for (int b = 0; b < 10; ++b)
        std::printf("  [%.1f, %.1f%s %5d %5.1f%% %s\n", b / 10.0, (b + 1) / 10.0, b == 9 ? "]" : ")", bins[b],
                    total ? 100.0 * bins[b] / total : 0.0, std::string(total ? 50 * bins[b] / total : 0, '#').c_str());
      std::printf("  below 0.8: %.1f%%\n", total ? 100.0 * j["ndtw_below_0_8"].get<int>() / total : 0.0);
    }
  }
  if (!a.scenes.empty() && !a.plot.empty()) {
    LAW_RETURN_IF_ERROR(DrawHistogram(bins, "episodes by nDTW of the shortest path to the reference", a.plot));
    std::fprintf(stderr, "wrote %s\n", a.plot.c_str());
  }
  return Status::Ok();
}

// ---- episode show -------------------------------------------------------------

struct ShowArgs {
  std::string dataset, split, episode, out, scenes;
};

Status RunShow(const ShowArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto split, episodes::LoadSplit(a.dataset, a.split, /*require_gt=*/true));
  const auto& d = split.data;
  const auto& gt = split.gt;
  auto it =
      std::find_if(d.episodes.begin(), d.episodes.end(), [&](const auto& e) { return e.episode_id == a.episode; });
  if (it == d.episodes.end())
    return Status::NotFound("episode '{}' is not in split {} ({} episodes)", a.episode, a.split, d.episodes.size());
  const auto& ep = *it;
  sim::WorldCache worlds(a.scenes.empty() ? a.dataset + "/scenes" : a.scenes);
  LAW_ASSIGN_OR_RETURN(auto world, worlds.Get(ep.scene_id));
  viz::MapOptions mo;
  mo.side_panel_px = 420;
  mo.draw_navmesh = false;
  viz::TopDownMap map(world->scene(), &world->navmesh(), mo);
  auto shortest = world->navmesh().ShortestPath(ep.start_position, ep.goal());
  if (shortest.ok()) map.DrawPath(*shortest, {220, 40, 40}, 4);
  auto g = gt.find(ep.episode_id);
  if (g != gt.end()) map.DrawPath(g->second.locations, {40, 80, 230}, 4);
  for (size_t i = 0; i < ep.reference_path.size(); ++i) {
    map.DrawMarker(ep.reference_path[i], {20, 40, 140}, 9);
    auto px = map.ToPixel(ep.reference_path[i]);
    map.DrawText({px.x - 4, px.y - 8}, std::to_string(i), 13, {255, 255, 255});
  }
  map.DrawMarker(ep.start_position, {250, 160, 20}, 5);
  float y = 10;
  y = map.DrawPanelText(y, "episode " + ep.episode_id + " (" + a.split + ")", 16, {0, 0, 0});
  y = map.DrawPanelText(y,
                        fmt::format("geodesic {:.1f} m, {} waypoints", ep.geodesic_distance, ep.reference_path.size()),
                        13, {60, 60, 60});
  if (g != gt.end() && shortest.ok()) {
    if (auto v = datagen::ShortestPathNdtw(world, ep, g->second); v.ok())
      y = map.DrawPanelText(y, fmt::format("nDTW(shortest, reference) = {:.2f}", *v), 13, {60, 60, 60});
  }
  y = map.DrawPanelText(y + 6, "blue: reference path   red: shortest path", 13, {60, 60, 60});
  y += 8;
  if (ep.sub_instructions.empty()) {
    map.DrawPanelText(y, ep.instruction_text, 14, {0, 0, 0});
  } else {
    for (const auto& s : ep.sub_instructions)
      y = map.DrawPanelText(y, fmt::format("{}->{}  {}", s.start_waypoint, s.end_waypoint, s.text), 14, {0, 0, 0}) + 4;
  }
  LAW_RETURN_IF_ERROR(map.Save(a.out));
  std::printf("wrote %s: episode %s, %zu waypoints, %zu sub-instructions\n", a.out.c_str(), ep.episode_id.c_str(),
              ep.reference_path.size(), ep.sub_instructions.size());
  return Status::Ok();
}

// ---- eval-oracle ----------------------------------------------------------------

struct EvalArgs {
  std::string dataset, split, oracle, out, scenes;
  int threads = 0;
  float label_shift = 0;     // > 0: count the labels a sideways shift of this many metres changes
  float action_noise = 0;    // share of steps that take a random move instead of the label
  float lookahead = 0.5f;    // LAW's candidates: waypoints farther than this
  float stop_radius = 0.5f;  // STOP within this of the final target
  uint64_t seed = 0;
};

// The oracle as the agent, optionally taking a random move (forward, left or
// right; never STOP) at a share of its steps, so that it also visits states off
// its own path as a learning agent does; with a label shift, it counts at every
// state whether the label changes when the agent stands that far to its side.
struct ShiftCounts {
  std::atomic<int64_t> states{0}, changed{0};
};
eval::AgentFactory NoisyOracleFactory(const oracle::OracleSpec& spec, const EvalArgs& a,
                                      std::shared_ptr<ShiftCounts> counts) {
  return [spec, a, counts](const sim::World& w, const episodes::Episode& ep,
                           const episodes::GroundTruth* gt) -> Result<eval::AgentFn> {
    LAW_ASSIGN_OR_RETURN(auto made, oracle::MakeOracle(spec, w.navmesh(), ep, gt));
    std::shared_ptr<const oracle::Oracle> o(std::move(made));
    auto rng = std::make_shared<core::Rng>(
        core::DeriveSeed(a.seed, "eval-oracle-noise", {std::hash<std::string>{}(ep.episode_id)}));
    const nav::NavMesh* nav = &w.navmesh();
    return eval::AgentFn([o, rng, nav, counts, a](const sim::Simulator& s) -> Result<sim::Action> {
      LAW_ASSIGN_OR_RETURN(sim::Action label, o->Label(s.pose()));
      if (a.label_shift > 0)
        if (auto changed = oracle::LabelChangesSideways(*o, *nav, s.pose(), label, a.label_shift)) {
          ++counts->states;
          counts->changed += *changed;
        }
      if (label != sim::Action::kStop && a.action_noise > 0 && rng->Uniform() < a.action_noise)
        return static_cast<sim::Action>(rng->UniformInt(1, 3));
      return label;
    });
  };
}

Status RunEvalOracle(const EvalArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto spec, oracle::ParseOracle(a.oracle));
  spec.lookahead = a.lookahead;
  spec.stop_radius = a.stop_radius;
  const bool need_gt = spec.kind == oracle::OracleKind::kLawStep || spec.kind == oracle::OracleKind::kLawN;
  LAW_ASSIGN_OR_RETURN(auto split, eval::OpenSplit(a.dataset, a.split, a.scenes, need_gt));
  eval::EvalOptions opt;
  opt.threads = a.threads;
  auto counts = std::make_shared<ShiftCounts>();
  const bool plain = a.label_shift == 0 && a.action_noise == 0;
  LAW_ASSIGN_OR_RETURN(
      auto results,
      eval::RunSplit(split, plain ? eval::OracleAgentFactory(spec) : NoisyOracleFactory(spec, a, counts), opt));
  const auto summary = eval::Summarize(results);
  std::printf(
      "%s on %s/%s: %zu episodes (%d errors)%s\n%s", spec.Name().c_str(), a.dataset.c_str(), a.split.c_str(),
      results.size(), summary.errors,
      a.action_noise > 0 ? fmt::format(", a random move at {:g}% of the steps", 100 * a.action_noise).c_str() : "",
      eval::MetricsTable(summary.means).c_str());
  const auto ends = eval::CountNoStopEnds(results);
  std::map<std::string, double> extra = eval::NoStopSummary(ends);  // results.json's summary beside the metrics
  if (a.action_noise > 0) extra["action_noise"] = a.action_noise;
  if (a.label_shift > 0) {
    const int64_t n = counts->states, k = counts->changed;
    std::printf("labels that a %.2f m shift to the left or right changes: %lld of %lld states (%.1f%%)\n",
                a.label_shift, static_cast<long long>(k), static_cast<long long>(n), n ? 100.0 * k / n : 0.0);
    extra["label_shift_m"] = a.label_shift;
    extra["label_shift_states"] = static_cast<double>(n);
    extra["label_shift_changed"] = n ? static_cast<double>(k) / n : NAN;
  }
  std::printf("%s\n", eval::NoStopLine(ends).c_str());
  for (const auto& r : results)
    if (!r.status.ok()) std::fprintf(stderr, "episode %s: %s\n", r.episode_id.c_str(), r.status.ToString().c_str());
  if (!a.out.empty()) {
    LAW_RETURN_IF_ERROR(eval::WriteResults(a.out, results, extra));
    std::printf("wrote %s\n", a.out.c_str());
  }
  return Status::Ok();
}

}  // namespace

void RegisterDatasetCommands(CLI::App& app) {
  auto* ds = app.add_subcommand("dataset", "generate and inspect VLN-CE datasets");
  ds->require_subcommand(1);
  auto gen = std::make_shared<GenArgs>();
  auto* g = ds->add_subcommand("gen", "procedural R2R-like dataset in the VLN-CE layout");
  g->add_option("--out", gen->o.out_dir, "output directory")->required();
  g->add_option("--houses", gen->o.houses, "train houses (train and val_seen)")->check(CLI::Range(1, 10000));
  g->add_option("--val-unseen-houses", gen->o.val_unseen_houses, "houses only in val_unseen")
      ->check(CLI::Range(0, 10000));
  g->add_option("--episodes-per-house", gen->o.episodes_per_house, "train episodes per house")
      ->check(CLI::Range(1, 100000));
  g->add_option("--val-episodes-per-house", gen->o.val_episodes_per_house, "val_seen / val_unseen episodes per house")
      ->check(CLI::Range(0, 100000));
  g->add_option("--seed", gen->o.seed, "dataset seed")->check(CLI::Range(uint64_t{0}, datagen::kMaxDatasetSeed));
  g->add_option("--test-houses", gen->o.test_houses,
                "a test split of this many houses of its own (seeds no other split of any dataset uses)")
      ->check(CLI::Range(0, 1000));
  g->add_option("--test-episodes-per-house", gen->o.test_episodes_per_house,
                "test episodes per house (default: --val-episodes-per-house)")
      ->check(CLI::Range(1, 100000));
  g->add_option("--test-seed", gen->o.test_seed, "the test split's seed (its houses and episodes)")
      ->check(CLI::Range(uint64_t{0}, datagen::kMaxDatasetSeed));
  g->add_flag("--test-only", gen->o.test_only,
              "write only the test split, into the dataset at --out (its generation.json gives the other splits' "
              "sizes and the preset, which must match)");
  g->add_option("--preset", gen->preset,
                "benchmark (routes the LAW oracles follow cleanly, 35% detours) or r2r-like (R2R's share of "
                "detours, no oracle filter: strays counted)")
      ->check(CLI::IsMember({"benchmark", "r2r-like"}));
  g->add_option("--detour-share", gen->detour_share,
                "share of episodes that take a described longer way (default: the preset's)")
      ->check(CLI::Range(0.0f, 1.0f));
  g->add_option("--min-progress", gen->min_progress,
                "each reference waypoint this much nearer the goal (m) than the one before, or 'off' (default: the "
                "preset's)");
  g->add_option("--two-floor-every", gen->o.two_floor_every, "every k-th house has two floors (0: none)")
      ->check(CLI::Range(0, 1000));
  g->add_option("--vocab", gen->o.vocab_path,
                "VLN-CE split whose instruction_vocab to use (default: the shared R2R val_seen)");
  g->callback([gen] { Finish(RunDatasetGen(*gen)); });

  auto st = std::make_shared<StatsArgs>();
  auto* s = ds->add_subcommand("stats", "statistics of a VLN-CE episodes file");
  s->add_option("--episodes", st->episodes, "{split}.json.gz")->required();
  s->add_option("--gt", st->gt, "{split}_gt.json.gz");
  s->add_option("--scenes", st->scenes, "scene directory: adds the nDTW(shortest path, step reference) histogram");
  s->add_option("--plot", st->plot, "PNG for the histogram (with --scenes)");
  s->add_flag("--json", st->json, "one JSON object");
  s->callback([st] { Finish(RunStats(*st)); });

  auto* ep = app.add_subcommand("episode", "look at episodes");
  ep->require_subcommand(1);
  auto sh = std::make_shared<ShowArgs>();
  auto* show = ep->add_subcommand("show", "top-down map of an episode with its paths and sub-instructions");
  show->add_option("--dataset", sh->dataset, "dataset directory")->required();
  show->add_option("--split", sh->split, "split")->required();
  show->add_option("--episode", sh->episode, "episode_id")->required();
  show->add_option("--out", sh->out, "output PNG")->required();
  show->add_option("--scenes", sh->scenes, "scene directory (default DATASET/scenes)");
  show->callback([sh] { Finish(RunShow(*sh)); });

  auto ev = std::make_shared<EvalArgs>();
  auto* e = app.add_subcommand("eval-oracle", "run an oracle as the agent over a split and print the metrics");
  e->add_option("--dataset", ev->dataset, "dataset directory")->required();
  e->add_option("--split", ev->split, "split")->required();
  e->add_option("--oracle", ev->oracle, "goal | law-pano | law-step | law-N")->required();
  e->add_option("--out", ev->out, "results.json");
  e->add_option("--scenes", ev->scenes, "scene directory (default DATASET/scenes)");
  e->add_option("--threads", ev->threads, "threads (0 = all cores)");
  e->add_option("--label-shift", ev->label_shift,
                "metres: at every state, whether the label changes with the agent that far to its left or right "
                "(how much the labels hang on where exactly the agent stands)")
      ->check(CLI::Range(0.0f, 5.0f));
  e->add_option("--action-noise", ev->action_noise,
                "share of steps that take a random move instead of the label (states off the oracle's path, as a "
                "learning agent visits)")
      ->check(CLI::Range(0.0f, 1.0f));
  e->add_option("--seed", ev->seed, "seed of the random moves");
  e->add_option("--lookahead", ev->lookahead,
                "LAW oracles: candidates are the waypoints farther than this (m; LAW's rule: 0.5)")
      ->check(CLI::Range(0.25f, 3.0f));
  e->add_option("--stop-radius", ev->stop_radius,
                "STOP once the final target is this near (m; VLN-CE: 0.5; dagger.stop_radius of the agents trained "
                "with the oracle)")
      ->check(CLI::Range(0.25f, 3.0f));
  e->callback([ev] { Finish(RunEvalOracle(*ev)); });
}

}  // namespace law::tools
