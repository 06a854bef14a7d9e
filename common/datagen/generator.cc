#include "common/datagen/generator.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "common/core/log.h"
#include "common/datagen/instructions.h"
#include "common/eval/evaluator.h"
#include "common/metrics/metrics.h"
#include "common/oracle/oracle.h"
#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"

namespace law::datagen {

using namespace episodes;  // NOLINT: this module writes episodes

using core::Result;
using core::Status;
using geometry::Pose;
using geometry::Vec3;

// R2R's share of episodes with nDTW(shortest path, reference) < 0.8 (about 6%,
// the paper's supplementary figure of R2R val_unseen).
constexpr float kR2rLowNdtwShare = 0.06f;

Result<GroundTruth> FollowRoute(std::shared_ptr<const sim::World> world, const Pose& start,
                                const std::vector<Vec3>& targets, int max_steps) {
  sim::SimConfig cfg;
  cfg.render_rgb = cfg.render_depth = false;
  cfg.max_steps = max_steps;
  sim::Simulator sim(world, cfg);
  LAW_RETURN_IF_ERROR(sim.Reset(start));
  nav::ShortestPathFollower follower(world->navmesh());
  GroundTruth gt;
  gt.locations.push_back(sim.pose().position);
  size_t t = 0;
  while (true) {
    LAW_ASSIGN_OR_RETURN(sim::Action a, follower.NextAction(sim.pose(), targets[t]));
    if (a == sim::Action::kStop) {
      if (t + 1 < targets.size()) {
        ++t;  // reached an intermediate target: head for the next one
        continue;
      }
    }
    if (sim.last().steps >= max_steps)
      return Status::Unavailable("route not finished after {} steps (target {} of {})", max_steps, t + 1,
                                 targets.size());
    LAW_ASSIGN_OR_RETURN(sim::StepOutcome o, sim.Step(a));
    gt.actions.push_back(static_cast<int>(a));
    if (a == sim::Action::kMoveForward) {
      gt.locations.push_back(sim.pose().position);
      ++gt.forward_steps;
    }
    if (o.stopped) break;
  }
  return gt;
}

Result<double> ShortestPathNdtw(std::shared_ptr<const sim::World> world, const Episode& ep, const GroundTruth& gt) {
  if (ep.goals.empty()) return Status::InvalidArgument("episode {} has no goal", ep.episode_id);
  LAW_ASSIGN_OR_RETURN(GroundTruth shortest,
                       FollowRoute(std::move(world), {ep.start_position, ep.StartQuat()}, {ep.goal()}));
  return metrics::Ndtw(shortest.locations, gt.locations);
}

namespace {

struct Route {
  std::vector<int> nodes;
  int via = -1;
};

// Concatenates shortest routes s -> via -> g; empty if a node repeats.
std::vector<int> ViaRoute(const NavGraph& g, int s, int via, int goal) {
  std::vector<int> a = g.Route(s, via), b = g.Route(via, goal);
  if (a.empty() || b.empty()) return {};
  a.insert(a.end(), b.begin() + 1, b.end());
  std::vector<int> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return {};
  return a;
}

// True if the LAW pano and step oracles, run as agents, stop at the goal along
// the reference (nDTW against the gt path at least `min_ndtw`). The candidate
// rule only considers waypoints nearer the goal than the agent, so a reference
// whose legs stray farther from the goal than their start makes it turn back.
// Per oracle: `clean` (the filter: stops within the goal radius + 0.25 m with
// nDTW >= min_ndtw) and `strays` (misses the goal by the success distance, or
// nDTW < min_ndtw). With `filter`, an episode pano is not clean on is not run
// with step (it is dropped either way).
struct LawCheck {
  bool pano_clean = true, step_clean = true, pano_strays = false, step_strays = false;
  bool clean() const { return pano_clean && step_clean; }
};
LawCheck LawFollows(std::shared_ptr<const sim::World> world, const Episode& ep, const GroundTruth& gt, float min_ndtw,
                    bool filter) {
  const auto& nav = world->navmesh();
  auto run = [&](std::vector<Vec3> waypoints) {
    auto law = std::make_shared<oracle::LawOracle>(nav, std::move(waypoints), ep.goal());
    eval::AgentFn agent = [law](const sim::Simulator& s) { return law->Label(s.pose()); };
    return eval::RunEpisode(world, ep, &gt, agent, {});
  };
  auto clean = [&](const eval::EpisodeResult& r) {
    return r.status.ok() && r.stopped && r.metrics.ne <= agent::kGoalRadius + 0.25f && r.metrics.ndtw >= min_ndtw;
  };
  auto strays = [&](const eval::EpisodeResult& r) {
    return !r.status.ok() || !r.metrics.success || r.metrics.ndtw < min_ndtw;
  };
  const eval::EpisodeResult pano = run(oracle::PanoWaypoints(ep));
  if (filter && !clean(pano)) return {false, false, strays(pano), false};
  const eval::EpisodeResult step = run(oracle::StepWaypoints(ep, gt));
  return {clean(pano), clean(step), strays(pano), strays(step)};
}

}  // namespace

Result<std::vector<GeneratedEpisode>> GenerateEpisodes(std::shared_ptr<const sim::World> world,
                                                       const std::string& scene_id, const NavGraph& graph,
                                                       const Vocabulary& vocab, const GeneratorOptions& opt, int count,
                                                       uint64_t seed, int64_t first_id, int* unknown) {
  if (!world->scene().semantics)
    return Status::InvalidArgument("{}: procedural episodes need scene semantics", scene_id);
  const auto& sem = *world->scene().semantics;
  const auto& nav = world->navmesh();
  if (graph.size() < opt.min_waypoints)
    return Status::Unavailable("{}: nav-graph has {} nodes, need at least {}", scene_id, graph.size(),
                               opt.min_waypoints);
  core::Rng rng(seed);
  std::vector<GeneratedEpisode> out;
  const int n = graph.size();
  int attempts = 0, detours = 0;
  while (static_cast<int>(out.size()) < count) {
    if (++attempts > count * 400)
      return Status::Unavailable("{}: only {} of {} episodes after {} attempts (house too small for {}-{} m routes?)",
                                 scene_id, out.size(), count, attempts, opt.min_geodesic, opt.max_geodesic);
    // Detours by quota, so the share holds however often a detour attempt fails.
    const bool want_detour = detours < std::lround(opt.detour_share * static_cast<float>(out.size() + 1));
    int s = static_cast<int>(rng.UniformInt(0, n - 1)), g = static_cast<int>(rng.UniformInt(0, n - 1));
    if (s == g) continue;
    const Vec3 start = graph.node(s).position, goal = graph.node(g).position;
    float geo = nav.GeodesicDistance(start, goal);
    if (!(geo >= opt.min_geodesic && geo <= opt.max_geodesic)) continue;
    if (graph.node(s).room < 0 || graph.node(g).room < 0) continue;  // start and stop inside rooms
    Route route{graph.Route(s, g)};
    if (want_detour) {
      route.nodes.clear();
      for (int k = 0; k < 30 && route.nodes.empty(); ++k) {
        int via = static_cast<int>(rng.UniformInt(0, n - 1));
        if (via == s || via == g || graph.node(via).room < 0) continue;
        auto r = ViaRoute(graph, s, via, g);
        float len = 0;
        for (size_t i = 1; i < r.size(); ++i) len += (graph.node(r[i]).position - graph.node(r[i - 1]).position).norm();
        if (r.size() < static_cast<size_t>(opt.min_waypoints) || r.size() > static_cast<size_t>(opt.max_waypoints) ||
            len > 2.2f * geo)
          continue;
        route = {r, via};
      }
      if (route.nodes.empty()) continue;
    }
    if (route.nodes.size() < static_cast<size_t>(opt.min_waypoints) ||
        route.nodes.size() > static_cast<size_t>(opt.max_waypoints))
      continue;
    std::vector<Vec3> waypoints;
    std::vector<int> rooms;
    for (int id : route.nodes) {
      waypoints.push_back(graph.node(id).position);
      rooms.push_back(graph.node(id).room);
    }
    // Like R2R paths, every waypoint is nearer the goal than the one before: a
    // described longer way still makes progress (and the LAW oracle's candidate
    // rule, which only looks at waypoints nearer the goal than the agent, can follow it).
    bool monotone = true;
    float prev = INFINITY;
    for (const auto& w : waypoints) {
      float to_goal = nav.GeodesicDistance(w, goal);
      monotone &= !(to_goal >= prev - opt.min_progress);  // -inf: always true
      prev = to_goal;
    }
    if (!monotone) continue;
    const float heading = static_cast<float>(rng.Uniform(-geometry::kPi, geometry::kPi));
    const Pose pose{start, geometry::QuatFromHeading(heading)};
    std::vector<Vec3> targets(waypoints.begin() + 1, waypoints.end());
    auto gt = FollowRoute(world, pose, targets);
    if (!gt.ok()) continue;
    auto shortest = FollowRoute(world, pose, {goal});
    if (!shortest.ok()) continue;
    float ndtw = static_cast<float>(metrics::Ndtw(shortest->locations, gt->locations));
    if (want_detour && ndtw >= opt.detour_max_ndtw) continue;
    if (!want_detour && ndtw < opt.shortest_min_ndtw) continue;

    GeneratedEpisode ge;
    Episode& ep = ge.episode;
    // The simulator's start (the node snapped again) is where the reference begins.
    waypoints.front() = gt->locations.front();
    ep.start_position = gt->locations.front();
    ep.start_rotation = geometry::QuatToXyzw(pose.rotation);
    ep.goals = {{goal, opt.goal_radius}};
    ep.reference_path = waypoints;
    const LawCheck law = LawFollows(world, ep, *gt, opt.validate_min_ndtw, opt.validate_law);
    if (opt.validate_law && !law.clean()) continue;
    ep.episode_id = std::to_string(first_id + static_cast<int64_t>(out.size()));
    ep.id_is_int = true;
    ep.trajectory_id = first_id + static_cast<int64_t>(out.size());
    ep.scene_id = scene_id;
    ep.geodesic_distance = geo;
    RouteDescription desc = DescribeRoute(sem, waypoints, rooms, heading, rng);
    ep.instruction_text = desc.text;
    ep.instruction_tokens = vocab.Encode(desc.text, opt.token_length, unknown);
    ep.sub_instructions = desc.subs;
    ge.gt = std::move(gt).value();
    ge.ndtw_shortest = ndtw;
    ge.detour = want_detour;
    ge.pano_strays = law.pano_strays;
    ge.step_strays = law.step_strays;
    detours += want_detour;
    out.push_back(std::move(ge));
  }
  return out;
}

Status ApplyPreset(const std::string& name, GeneratorOptions* o) {
  if (name == "benchmark") {
    *o = GeneratorOptions{};
  } else if (name == "r2r-like") {
    *o = GeneratorOptions{};
    o->detour_share = kR2rLowNdtwShare;
    o->shortest_min_ndtw = o->detour_max_ndtw;
    o->min_progress = -INFINITY;
    o->validate_law = false;
  } else {
    return Status::InvalidArgument("dataset preset '{}': expected benchmark or r2r-like", name);
  }
  return Status::Ok();
}

Result<DatasetSummary> GenerateDataset(const DatasetOptions& o, const std::function<void(int, int)>& progress) {
  namespace fs = std::filesystem;
  if (!o.test_only &&
      (o.houses < 1 || o.val_unseen_houses < 0 || o.episodes_per_house < 1 || o.val_episodes_per_house < 0))
    return Status::InvalidArgument("need at least 1 house and 1 episode per house (houses {}, episodes {})", o.houses,
                                   o.episodes_per_house);
  const int test_episodes = o.test_episodes_per_house < 0 ? o.val_episodes_per_house : o.test_episodes_per_house;
  if (o.test_houses < 0 || (o.test_houses > 0 && test_episodes < 1) || (o.test_only && o.test_houses < 1))
    return Status::InvalidArgument(
        "a test split needs at least 1 house and 1 episode per house (test houses {}, "
        "episodes {})",
        o.test_houses, test_episodes);
  const uint64_t main_houses = o.test_only ? 0 : static_cast<uint64_t>(o.houses + o.val_unseen_houses);
  if (main_houses > kHousesPerSeed || static_cast<uint64_t>(o.test_houses) > kHousesPerSeed)
    return Status::InvalidArgument("at most {} houses per split family (houses + val_unseen houses {}, test houses {})",
                                   kHousesPerSeed, main_houses, o.test_houses);
  if (o.seed > kMaxDatasetSeed || o.test_seed > kMaxDatasetSeed)
    return Status::InvalidArgument("dataset seed {} / test seed {}: at most {}", o.seed, o.test_seed, kMaxDatasetSeed);
  LAW_ASSIGN_OR_RETURN(Dataset vocab_src, LoadDataset(o.vocab_path));
  if (vocab_src.vocab.size() == 0) return Status::NotFound("{}: has no instruction_vocab", o.vocab_path);
  Dataset splits[kNumSplits];
  GroundTruthMap gts[kNumSplits];
  for (auto& s : splits) s.vocab = vocab_src.vocab;
  DatasetSummary sum;
  // The houses in order: train/val_seen, val_unseen, test. Episode ids run on over
  // them, so the test split's come after every other split's.
  const int total_houses = static_cast<int>(main_houses) + o.test_houses;
  int64_t next_id = 1;
  if (o.test_only) {  // the ids the other splits take
    next_id += static_cast<int64_t>(o.houses) * (o.episodes_per_house + o.val_episodes_per_house) +
               static_cast<int64_t>(o.val_unseen_houses) * o.val_episodes_per_house;
  }
  // One house and its episodes. A test house that cannot hold its episodes
  // (Unavailable: too small for the routes) is skipped, its scene removed, and the
  // next one taken in its place; in the other splits that is an error, as before.
  int done = 0;
  auto house = [&](bool test, int k) -> Result<bool> {
    scene::HouseOptions ho;
    ho.seed = test ? kTestHouseSeeds + o.test_seed * kHousesPerSeed + static_cast<uint64_t>(k)
                   : o.seed * kHousesPerSeed + static_cast<uint64_t>(k);
    ho.floors = (o.two_floor_every > 0 && k % o.two_floor_every == o.two_floor_every - 1) ? 2 : 1;
    LAW_ASSIGN_OR_RETURN(scene::Scene built, scene::GenerateHouse(ho));
    const std::string name =
        test ? "test_house_" + std::to_string(ho.seed - kTestHouseSeeds) : "house_" + std::to_string(ho.seed);
    const std::string scene_id = "procedural/" + name + "/" + name + ".glb";
    const fs::path scene_path = fs::path(o.out_dir) / "scenes" / scene_id;
    std::error_code ec;
    fs::create_directories(scene_path.parent_path(), ec);
    if (ec) return Status::IoError("cannot create '{}': {}", scene_path.parent_path().string(), ec.message());
    LAW_RETURN_IF_ERROR(scene::WriteScene(built, scene_path.string()));
    LAW_ASSIGN_OR_RETURN(auto world, sim::World::Load(scene_path.string()));
    NavGraph graph = NavGraph::Build(*world->scene().semantics, world->navmesh());
    const bool unseen = !test && k >= o.houses;
    for (int part = 0; part < (unseen || test ? 1 : 2); ++part) {
      const int split = test ? 3 : unseen ? 2 : part;
      const int count = split == 0 ? o.episodes_per_house : split == 3 ? test_episodes : o.val_episodes_per_house;
      if (count == 0) continue;
      auto eps = GenerateEpisodes(world, scene_id, graph, vocab_src.vocab, o.generator, count,
                                  ho.seed * 7919 + 13 * static_cast<uint64_t>(split) + 1, next_id, &sum.unknown_tokens);
      if (!eps.ok() && test && eps.status().code() == core::StatusCode::kUnavailable) {
        fs::remove_all(scene_path.parent_path(), ec);
        sum.test_skipped.push_back(k);
        return false;
      }
      if (!eps.ok()) return eps.status();
      next_id += count;
      for (auto& ge : *eps) {
        sum.detours += ge.detour;
        sum.below_08 += ge.ndtw_shortest < 0.8f;
        sum.pano_strays += ge.pano_strays;
        sum.step_strays += ge.step_strays;
        if (test) {
          sum.test_detours += ge.detour;
          sum.test_below_08 += ge.ndtw_shortest < 0.8f;
        }
        gts[split][ge.episode.episode_id] = std::move(ge.gt);
        splits[split].episodes.push_back(std::move(ge.episode));
      }
      sum.episodes[split] += count;
    }
    if (progress) progress(++done, total_houses);
    return true;
  };
  for (int h = 0; h < static_cast<int>(main_houses); ++h) LAW_RETURN_IF_ERROR(house(false, h).status());
  for (int k = 0, made = 0; made < o.test_houses; ++k) {
    if (k >= static_cast<int>(kHousesPerSeed))
      return Status::Unavailable("test split: only {} of {} houses hold {} episodes among the first {}", made,
                                 o.test_houses, test_episodes, kHousesPerSeed);
    LAW_ASSIGN_OR_RETURN(bool kept, house(true, k));
    made += kept;
  }
  for (int s = 0; s < kNumSplits; ++s) {
    if (splits[s].episodes.empty()) continue;
    std::error_code ec;
    const fs::path split_dir = fs::path(o.out_dir) / kSplitNames[s];
    fs::create_directories(split_dir, ec);
    if (ec) return Status::IoError("cannot create '{}': {}", split_dir.string(), ec.message());
    LAW_RETURN_IF_ERROR(SaveDataset(splits[s], SplitPath(o.out_dir, kSplitNames[s])));
    LAW_RETURN_IF_ERROR(SaveGroundTruth(gts[s], GroundTruthPath(o.out_dir, kSplitNames[s])));
  }
  return sum;
}

}  // namespace law::datagen
