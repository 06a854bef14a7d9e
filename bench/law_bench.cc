// Benchmarks of the world: renderer (packets vs the per-ray rtcIntersect1 loop),
// simulator steps, navmesh queries. Every figure with a baseline is measured side
// by side in the same run. Writes build/bench-results.json (--results=PATH).
#include <benchmark/benchmark.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/core/fileio.h"
#include "common/core/process.h"
#include "common/datagen/generator.h"
#include "common/oracle/oracle.h"
#include "common/policy/perf.h"
#include "common/policy/policy.h"
#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"
#include "common/sim/simulator.h"
#include "common/store/trajectory.h"
#include "common/store/trajectory_store.h"
#include "learner/prefetch.h"
#include "learner/trainer.h"

namespace law {
namespace {

using geometry::Pose;

// The benchmark scene: a furnished 10-room house, fixed seed.
const sim::World& BenchWorld() {
  static std::shared_ptr<const sim::World> world = [] {
    scene::HouseOptions o;
    o.seed = 2024;
    o.min_rooms = o.max_rooms = 10;
    auto w = sim::World::FromScene(std::move(scene::GenerateHouse(o)).value());
    if (!w.ok()) std::abort();
    return std::move(w).value();
  }();
  return *world;
}

std::shared_ptr<const sim::World> BenchWorldPtr() {
  return std::shared_ptr<const sim::World>(&BenchWorld(), [](const sim::World*) {});
}

std::vector<Pose> Poses(int n) {
  core::Rng rng(7);
  std::vector<Pose> poses;
  for (int i = 0; i < n; ++i)
    poses.push_back({BenchWorld().navmesh().RandomNavigablePoint(rng),
                     geometry::QuatFromHeading(static_cast<float>(rng.Uniform(-3.14159, 3.14159)))});
  return poses;
}

void BM_Render(benchmark::State& state) {
  const auto mode = static_cast<render::TraceMode>(state.range(0));
  render::CameraSpec cam;
  cam.width = cam.height = static_cast<int>(state.range(1));
  std::vector<float> depth(cam.width * cam.height);
  std::vector<uint8_t> rgb(cam.width * cam.height * 3);
  auto poses = Poses(64);
  size_t i = 0;
  for (auto _ : state) {
    auto st = BenchWorld().renderer().Render(poses[i++ % poses.size()], cam, depth.data(), rgb.data(), nullptr, mode);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(depth.data());
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["mrays_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * cam.width * cam.height / 1e6, benchmark::Counter::kIsRate);
}

void RenderArgs(benchmark::internal::Benchmark* b) {
  for (int res : {128, 256})
    for (auto mode : {render::TraceMode::kSingle, render::TraceMode::kPacket4, render::TraceMode::kPacket8,
                      render::TraceMode::kPacket16})
      b->Args({static_cast<int>(mode), res});
  b->ArgNames({"mode", "res"})->Unit(benchmark::kMicrosecond)->MinTime(1.0);
}
BENCHMARK(BM_Render)->Apply(RenderArgs);

// One simulator step: action, navmesh move, RGB-D render at 128x128.
void BM_SimStep(benchmark::State& state) {
  sim::SimConfig c;
  c.camera.width = c.camera.height = 128;
  c.trace_mode = static_cast<render::TraceMode>(state.range(0));
  c.max_steps = 1 << 30;
  sim::Simulator sim(BenchWorldPtr(), c);
  std::vector<float> depth(128 * 128);
  std::vector<uint8_t> rgb(128 * 128 * 3);
  auto poses = Poses(1);
  if (!sim.Reset(poses[0]).ok()) std::abort();
  core::Rng rng(3);
  for (auto _ : state) {
    // Mostly forward, as agents are: 60% forward, 20% each turn.
    double u = rng.Uniform();
    sim::Action a = u < 0.6 ? sim::Action::kMoveForward : u < 0.8 ? sim::Action::kTurnLeft : sim::Action::kTurnRight;
    auto r = sim.Step(a, {depth.data(), rgb.data()});
    benchmark::DoNotOptimize(r);
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimStep)
    ->Arg(static_cast<int>(render::TraceMode::kSingle))
    ->Arg(static_cast<int>(render::TraceMode::kPacket8))
    ->ArgName("mode")
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(1.0);

// Per-query latency distribution: each query is timed on its own.
template <typename Query>
void LatencyBench(benchmark::State& state, Query query) {
  core::Rng rng(11);
  std::vector<std::pair<geometry::Vec3, geometry::Vec3>> pairs;
  for (int i = 0; i < 2000; ++i)
    pairs.emplace_back(BenchWorld().navmesh().RandomNavigablePoint(rng),
                       BenchWorld().navmesh().RandomNavigablePoint(rng));
  std::vector<double> us;
  size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ % pairs.size()];
    auto t0 = std::chrono::steady_clock::now();
    query(a, b);
    auto t1 = std::chrono::steady_clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
}

void BM_GeodesicDistance(benchmark::State& state) {
  LatencyBench(state, [](const auto& a, const auto& b) {
    benchmark::DoNotOptimize(BenchWorld().navmesh().GeodesicDistance(a, b));
  });
}
BENCHMARK(BM_GeodesicDistance)->Unit(benchmark::kMicrosecond)->Iterations(20000);

void BM_ShortestPath(benchmark::State& state) {
  LatencyBench(
      state, [](const auto& a, const auto& b) { benchmark::DoNotOptimize(BenchWorld().navmesh().ShortestPath(a, b)); });
}
BENCHMARK(BM_ShortestPath)->Unit(benchmark::kMicrosecond)->Iterations(20000);

// Navmesh: building from triangles vs loading the cache written next to a scene.
void BM_NavmeshBuild(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(nav::NavMesh::Build(BenchWorld().scene().mesh));
}
BENCHMARK(BM_NavmeshBuild)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_NavmeshCacheLoad(benchmark::State& state) {
  const std::string bytes = BenchWorld().navmesh().Serialize(1);
  for (auto _ : state) {
    auto r = nav::NavMesh::Deserialize(bytes, 1, nav::NavMeshSettings{}, "bench");
    if (!r.ok()) std::abort();
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_NavmeshCacheLoad)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// LAW labelling on the actor's hot path: one label per simulator step, measured
// along the reference path of generated episodes in the benchmark house (poses
// off the path too: the follower's positions with some random turns).
struct LabelFixture {
  std::vector<std::unique_ptr<oracle::Oracle>> oracles;
  std::vector<Pose> poses;  // poses[i] belongs to oracles[i % oracles.size()]
};

const LabelFixture& Labels(oracle::OracleKind kind) {
  static std::map<int, LabelFixture> cache;
  auto& f = cache[static_cast<int>(kind)];
  if (!f.oracles.empty()) return f;
  auto world = BenchWorldPtr();
  datagen::NavGraph graph = datagen::NavGraph::Build(*world->scene().semantics, world->navmesh());
  auto vocab = episodes::Vocabulary::FromWords({"<pad>", "<unk>"});
  auto eps = datagen::GenerateEpisodes(world, "bench", graph, *vocab, {}, 16, 99, 1);
  if (!eps.ok()) std::abort();
  core::Rng rng(5);
  for (const auto& ge : *eps) {
    auto o = oracle::MakeOracle({kind, 4}, world->navmesh(), ge.episode, &ge.gt);
    if (!o.ok()) std::abort();
    f.oracles.push_back(std::move(o).value());
  }
  for (int k = 0; k < 64; ++k)
    for (size_t e = 0; e < eps->size(); ++e) {
      const auto& locs = (*eps)[e].gt.locations;
      Pose p{locs[rng.UniformInt(0, static_cast<int64_t>(locs.size()) - 1)],
             geometry::QuatFromHeading(static_cast<float>(rng.Uniform(-3.14159, 3.14159)))};
      f.poses.push_back(p);
    }
  return f;
}

void BM_OracleLabel(benchmark::State& state) {
  const auto& f = Labels(static_cast<oracle::OracleKind>(state.range(0)));
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % f.poses.size();
    benchmark::DoNotOptimize(f.oracles[k % f.oracles.size()]->Label(f.poses[k]));
  }
}
BENCHMARK(BM_OracleLabel)
    ->Arg(static_cast<int>(oracle::OracleKind::kGoal))
    ->Arg(static_cast<int>(oracle::OracleKind::kLawPano))
    ->Arg(static_cast<int>(oracle::OracleKind::kLawStep))
    ->Arg(static_cast<int>(oracle::OracleKind::kLawN))
    ->ArgName("oracle")
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(1.0);

// Policy: training samples/s (steps through the full loss and an Adam step) and
// batched inference steps/s, on synthetic observations of 40-step episodes.
std::vector<policy::EpisodeData> SyntheticEpisodes(const policy::PolicyConfig& c, int n, int steps, uint64_t seed = 1) {
  core::Rng rng(seed);
  std::vector<policy::EpisodeData> out(n);
  for (auto& d : out) {
    d.tokens.assign(60, 0);
    for (int i = 0; i < 40; ++i) d.tokens[i] = static_cast<int>(rng.UniformInt(2, c.vocab_size - 1));
    d.steps = steps;
    d.depth.resize(static_cast<size_t>(steps) * c.depth_size * c.depth_size);
    for (auto& v : d.depth) v = static_cast<uint16_t>(rng.UniformInt(0, 65535));
    d.rgb.resize(static_cast<size_t>(steps) * c.rgb_size * c.rgb_size * 3);
    for (auto& v : d.rgb) v = static_cast<uint8_t>(rng.UniformInt(0, 255));
    for (int t = 0; t < steps; ++t) {
      d.prev_action.push_back(t == 0 ? -1 : 1);
      d.oracle_action.push_back(t == steps - 1 ? 0 : 1 + t % 3);
      d.progress.push_back(static_cast<float>(t) / steps);
    }
  }
  return out;
}

// Rates from wall time: the trainer runs on several threads, and Google Benchmark's
// kIsRate divides by the main thread's CPU time.
void TrainBench(benchmark::State& state, const policy::PolicyConfig& cfg, const std::vector<int>& steps) {
  auto p = policy::Policy::Create(cfg, 1);
  if (!p.ok()) std::abort();
  std::vector<policy::EpisodeData> eps;
  for (int n : steps) eps.push_back(std::move(SyntheticEpisodes(cfg, 1, n)[0]));
  std::vector<const policy::EpisodeData*> batch;
  for (auto& e : eps) batch.push_back(&e);
  int64_t samples = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto st = (*p)->TrainStep(batch, {});
    if (!st.ok()) std::abort();
    samples += st->steps;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double flops = 0;  // per batch
  for (int n : steps) flops += n * policy::FlopsPerSample(cfg, n, 40).training;
  state.counters["samples_per_s"] = samples / seconds;
  state.counters["gflops"] = static_cast<double>(state.iterations()) * flops / seconds / 1e9;
  state.counters["parameters"] = static_cast<double>((*p)->num_parameters());
}

// The experiment preset's CMA (hidden 64, 32x32 RGB-D; configs/experiment/*.yaml)
// on DAgger-like mixed lengths, `batch` episodes a step, on `threads` compute
// threads: the learner's training phase. Run with OMP_WAIT_POLICY as the
// learner's process has it (scripts/bench.sh runs it both ways).
policy::PolicyConfig PresetPolicy() {
  policy::PolicyConfig c;
  c.hidden = 64;
  c.text_hidden = 32;
  c.depth_size = c.rgb_size = 32;
  c.depth_channels = c.rgb_channels = 16;
  c.spatial_embed = 8;
  c.depth_out = c.rgb_out = 16;
  return c;
}
// `frozen`: the encoders frozen (policy.freeze_encoders, the four-hour preset's
// recipe with pretrained encoders: they run without gradients).
void BM_TrainPhase(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  const int before = policy::ComputeThreads();
  policy::SetComputeThreads(threads);
  std::vector<int> steps;
  for (int i = 0; i < batch; ++i) steps.push_back(30 + (i * 17) % 41);  // 30..70 steps
  policy::PolicyConfig cfg = PresetPolicy();
  cfg.freeze_encoders = state.range(2) != 0;
  TrainBench(state, cfg, steps);
  policy::SetComputeThreads(before);
}
BENCHMARK(BM_TrainPhase)
    ->Args({5, 1, 0})
    ->Args({5, 2, 0})
    ->Args({16, 1, 0})
    ->Args({16, 2, 0})
    ->Args({16, 2, 1})
    ->Args({32, 2, 1})
    ->Args({64, 2, 1})
    ->ArgNames({"batch", "threads", "frozen"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

// Five 40-step episodes (200 samples).
void BM_TrainStep(benchmark::State& state) {
  TrainBench(state, state.range(0) ? policy::PolicyConfig::Paper() : policy::PolicyConfig{}, {40, 40, 40, 40, 40});
}
BENCHMARK(BM_TrainStep)->Arg(0)->ArgName("paper")->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_TrainStep)->Arg(1)->ArgName("paper")->Unit(benchmark::kMillisecond)->Iterations(2);

// The same 200 samples as episodes of 20 to 60 steps, as DAgger batches are: padded to
// 60, a third of the batch's step slots are padding.
void BM_TrainStepMixedLengths(benchmark::State& state) { TrainBench(state, {}, {20, 30, 40, 50, 60}); }
BENCHMARK(BM_TrainStepMixedLengths)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The trainer reading from a store on disk: records of BM_TrainStep's shape (40
// steps, 60 tokens, CPU-default observations; ToEpisodeData gives back the
// synthetic episode), written with store::EncodeTrajectory one at a time.
store::TrajectoryRecord SyntheticRecord(const policy::PolicyConfig& c, uint64_t seed, int steps = 40) {
  const policy::EpisodeData d = std::move(SyntheticEpisodes(c, 1, steps, seed)[0]);
  const size_t depth = static_cast<size_t>(c.depth_size) * c.depth_size, rgb = depth * 3;
  store::TrajectoryRecord t;
  t.instruction_tokens = d.tokens;
  t.depth_size = c.depth_size;
  t.rgb_size = c.rgb_size;
  for (int s = 0; s < d.steps; ++s) {
    store::StepRecord r;
    r.depth.assign(d.depth.begin() + s * depth, d.depth.begin() + (s + 1) * depth);
    r.rgb.assign(d.rgb.begin() + s * rgb, d.rgb.begin() + (s + 1) * rgb);
    r.prev_action = d.prev_action[s];
    r.oracle_action = r.taken_action = d.oracle_action[s];
    r.progress = d.progress[s];
    t.steps.push_back(std::move(r));
  }
  t.seq = seed;
  return t;
}

// A store file in the temp directory, removed with it.
struct BenchStore {
  explicit BenchStore(const std::string& name)
      : path((std::filesystem::temp_directory_path() / ("law_bench_" + std::to_string(::getpid()) + "_" + name))
                 .string()),
        store(std::move(store::TrajectoryStore::Open(path)).value()) {}
  ~BenchStore() { std::filesystem::remove(path); }
  void GrowTo(const policy::PolicyConfig& c, size_t n) {
    while (store.size() < n)
      if (!store.Append(store::EncodeTrajectory(SyntheticRecord(c, 100 + store.size()))).ok()) std::abort();
  }
  std::string path;
  store::TrajectoryStore store;
};

config::TrainConfig BenchTraining() {
  config::TrainConfig t;
  t.epochs = 1;
  t.batch_size = 5;  // as BM_TrainStep: 200 samples per batch
  return t;
}

// One pass (epoch) per iteration over 40 records, through the prefetcher: 8 batches.
void BM_TrainFromStore(benchmark::State& state) {
  const config::TrainConfig cfg = BenchTraining();
  BenchStore s("train_from_store.log");
  s.GrowTo(cfg.policy, 40);
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  learner::Trainer trainer(*p, cfg);
  int64_t samples = 0, batches = 0;
  int iteration = 0;
  double wait = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto rep = trainer.TrainIteration(s.store, iteration++);
    if (!rep.ok()) std::abort();
    samples += static_cast<int64_t>(rep->records) * 40;
    batches += rep->batches;
    wait += rep->input_wait_seconds;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  state.counters["samples_per_s"] = samples / seconds;
  // The consumer's time blocked on the prefetcher: the pipeline's whole cost in
  // wall time, apart from its thread's CPU (BM_LoadEpisode x 5 per batch).
  state.counters["input_wait_ms_per_batch"] = 1e3 * wait / static_cast<double>(batches);
}
BENCHMARK(BM_TrainFromStore)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The same 40 episodes held in memory and trained on in batches of 5, without
// the store or the prefetcher: BM_TrainFromStore's work minus its input path
// (BM_TrainStep repeats one episode five times).
void BM_TrainInMemory40(benchmark::State& state) {
  const config::TrainConfig cfg = BenchTraining();
  std::vector<policy::EpisodeData> eps;
  for (uint64_t i = 0; i < 40; ++i) eps.push_back(std::move(SyntheticEpisodes(cfg.policy, 1, 40, 100 + i)[0]));
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  p->SetLearningRate(cfg.lr);
  int64_t samples = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    for (size_t b = 0; b < eps.size(); b += 5) {
      std::vector<const policy::EpisodeData*> batch;
      for (size_t k = b; k < b + 5; ++k) batch.push_back(&eps[k]);
      auto st = p->TrainStep(batch, {cfg.inflection_coef, cfg.progress_alpha});
      if (!st.ok()) std::abort();
      samples += st->steps;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  state.counters["samples_per_s"] = samples / seconds;
}
BENCHMARK(BM_TrainInMemory40)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The trainer's feature cache (learner/trainer.h) at the
// experiment's model (PresetPolicy, frozen encoders, batch 16, both cores) on
// DAgger-like lengths: 64 records of 30-120 steps, every fourth at 250 (an agent
// that never stopped). One pass per iteration after a first (untimed) one: with
// the cache on, every record comes from it, as most of the aggregate does in a
// DAgger iteration. Baseline: the cache off.
void BM_TrainFeatureCache(benchmark::State& state) {
  config::TrainConfig cfg;
  cfg.policy = PresetPolicy();
  cfg.policy.freeze_encoders = true;
  cfg.epochs = 1;
  cfg.batch_size = 16;
  cfg.max_steps = 250;
  cfg.feature_cache_mb = state.range(0) ? 4096 : 0;
  BenchStore s("train_cache.log");
  for (uint64_t i = 0; i < 64; ++i) {
    const int steps = i % 4 == 3 ? 250 : 30 + static_cast<int>(i * 37 % 91);
    if (!s.store.Append(store::EncodeTrajectory(SyntheticRecord(cfg.policy, 100 + i, steps))).ok()) std::abort();
  }
  const int before = policy::ComputeThreads();
  policy::SetComputeThreads(2);
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  learner::Trainer trainer(*p, cfg);
  int iteration = 0;
  if (!trainer.TrainIteration(s.store, iteration++).ok()) std::abort();
  uint64_t samples = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto rep = trainer.TrainIteration(s.store, iteration++);
    if (!rep.ok()) std::abort();
    samples += rep->samples;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  state.counters["samples_per_s"] = static_cast<double>(samples) / seconds;
  policy::SetComputeThreads(before);
}
BENCHMARK(BM_TrainFeatureCache)->Arg(0)->Arg(1)->ArgName("cache")->Unit(benchmark::kSecond)->MinTime(10.0);

// ---- The learner's training phase at the default preset
// (configs/experiment/wide-stop.yaml: its model, batch and threads, its encoders
// frozen as the experiment runs load them, the feature cache), over a store of
// the size and episode lengths of a default-preset run's last iteration: 8,053
// records, the newest 1,008 of them read from the store and encoded during the
// pass, the rest from the cache that earlier iterations filled, as in the
// learner. The lengths are the percentiles of the final store of a wide-stop goal
// run (seed 1, commit 74d4ee0, `law store list --labels`): mean 64, median 50, 1.5%
// at the 250-step limit; instruction words the deciles of the benchmark dataset's
// training episodes (mean 30). Frames are arbitrary: no cost depends on them.
constexpr int kPresetLengthPercentiles[101] = {
    1,  19, 22, 23, 25, 26, 26, 27, 28, 29,  29,  30,  31,  31,  32,  32,  33,  34,  34,  35,  35,  36,  36, 36, 37, 37,
    38, 38, 39, 39, 40, 40, 41, 41, 42, 42,  43,  43,  44,  44,  45,  45,  46,  46,  47,  47,  48,  48,  49, 50, 50, 51,
    51, 52, 52, 53, 54, 54, 55, 56, 57, 57,  58,  59,  60,  61,  62,  62,  63,  64,  65,  66,  67,  68,  70, 71, 72, 74,
    75, 77, 79, 81, 84, 86, 89, 93, 96, 101, 106, 113, 120, 128, 135, 145, 155, 167, 181, 198, 228, 250, 250};
constexpr int kPresetWordDeciles[11] = {8, 19, 23, 25, 27, 30, 32, 34, 37, 42, 67};
constexpr size_t kPresetRecords = 8053, kPresetNewest = 1008;

int FromQuantiles(const int* table, int n, double u) {
  const double x = u * (n - 1);
  const int i = std::min(n - 2, static_cast<int>(x));
  return static_cast<int>(std::lround(table[i] + (table[i + 1] - table[i]) * (x - i)));
}

struct PresetStore {
  config::TrainConfig cfg;
  std::unique_ptr<BenchStore> s;
  std::string error;  // why there is none
};

const PresetStore& DefaultPresetStore() {
  static PresetStore p = [] {
    PresetStore out;
    auto cfg = config::TrainConfig::FromFile("configs/experiment/wide-stop.yaml");
    if (!cfg.ok()) {
      out.error = "configs/experiment/wide-stop.yaml (run from the checkout): " + cfg.status().ToString();
      return out;
    }
    out.cfg = *cfg;
    out.cfg.policy.freeze_encoders = true;
    out.cfg.epochs = 1;
    const policy::PolicyConfig& c = out.cfg.policy;
    const size_t depth = static_cast<size_t>(c.depth_size) * c.depth_size, rgb = depth * 3;
    core::Rng rng(5);
    std::vector<uint16_t> depth_pool(64 * depth);
    std::vector<uint8_t> rgb_pool(64 * rgb);
    for (auto& v : depth_pool) v = static_cast<uint16_t>(rng.UniformInt(0, 65535));
    for (auto& v : rgb_pool) v = static_cast<uint8_t>(rng.UniformInt(0, 255));
    out.s = std::make_unique<BenchStore>("preset.log");
    std::fprintf(stderr, "bench: writing a store of %zu records of the default preset's lengths\n", kPresetRecords);
    std::vector<std::string> batch;
    for (size_t i = 0; i < kPresetRecords; ++i) {
      store::TrajectoryRecord t;
      const int words = FromQuantiles(kPresetWordDeciles, 11, rng.Uniform());
      t.instruction_tokens.assign(200, 0);
      for (int w = 0; w < words; ++w) t.instruction_tokens[w] = static_cast<int>(rng.UniformInt(2, c.vocab_size - 1));
      t.depth_size = c.depth_size;
      t.rgb_size = c.rgb_size;
      const int steps = std::max(1, FromQuantiles(kPresetLengthPercentiles, 101, rng.Uniform()));
      for (int k = 0; k < steps; ++k) {
        const size_t f = static_cast<size_t>(rng.UniformInt(0, 63));
        store::StepRecord r;
        r.depth.assign(depth_pool.begin() + f * depth, depth_pool.begin() + (f + 1) * depth);
        r.rgb.assign(rgb_pool.begin() + f * rgb, rgb_pool.begin() + (f + 1) * rgb);
        r.prev_action = k == 0 ? -1 : 1;
        r.oracle_action = r.taken_action = k == steps - 1 ? 0 : 1 + static_cast<int>(rng.UniformInt(0, 2));
        r.progress = static_cast<float>(k) / steps;
        t.steps.push_back(std::move(r));
      }
      t.seq = i;
      batch.push_back(store::EncodeTrajectory(t));
      if (batch.size() == 256 || i + 1 == kPresetRecords) {
        if (!out.s->store.AppendBatch({batch.begin(), batch.end()}).ok()) std::abort();
        batch.clear();
      }
    }
    return out;
  }();
  return p;
}

// One pass as the learner's last iteration makes it, on the eager modules
// (kernels:0, the reference and the path before the fused kernels) or the fused
// kernels (kernels:1), on every core. The cache is filled first by a pass over the
// older records (untimed); then the pass over all of them is timed, and a second
// pass over 640 cached records runs under the OpProfiler: operators per step, the
// FLOPs performed (achieved GFLOP/s = FLOPs per sample x samples/s), padding.
void BM_LearnerTrainPhase(benchmark::State& state) {
  const PresetStore& p = DefaultPresetStore();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  config::TrainConfig cfg = p.cfg;
  cfg.train_kernels = state.range(0) ? "fused" : "eager";
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int before = policy::ComputeThreads();
  policy::SetComputeThreads(threads);
  auto policy = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  learner::Trainer trainer(*policy, cfg);
  const size_t n = p.s->store.size();
  std::vector<uint8_t> older(n, 0);
  for (size_t i = n - kPresetNewest; i < n; ++i) older[i] = 1;
  if (!trainer.TrainIteration(p.s->store, 0, &older).ok()) std::abort();
  uint64_t samples = 0, computed = 0;
  trainer.OnStep([&](const policy::TrainStats& st) { computed += st.computed_steps; });
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto rep = trainer.TrainIteration(p.s->store, 1);
    if (!rep.ok()) std::abort();
    samples += rep->samples;
    state.counters["input_wait_s"] = rep->input_wait_seconds;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rate = static_cast<double>(samples) / seconds;
  state.counters["samples_per_s"] = rate;
  state.counters["padding"] = samples ? 1.0 - static_cast<double>(samples) / static_cast<double>(computed) : 0;
  std::vector<uint8_t> some(n, 1);
  for (size_t i = 0; i < 640; ++i) some[i] = 0;
  trainer.OnStep({});
  policy::OpProfile prof;
  uint64_t profiled_samples = 0;
  {
    policy::OpProfiler profiler;
    auto rep = trainer.TrainIteration(p.s->store, 2, &some);
    if (!rep.ok()) std::abort();
    profiled_samples = rep->samples;
    prof = profiler.Read();
  }
  const double per_step = 1.0 / std::max<int64_t>(1, prof.steps);
  const double flops_per_sample = prof.flops() / std::max<uint64_t>(1, profiled_samples);
  state.counters["gflops"] = flops_per_sample * rate / 1e9;
  state.counters["mflop_per_sample"] = flops_per_sample / 1e6;
  state.counters["ops_forward"] = static_cast<double>(prof.forward.ops) * per_step;
  state.counters["ops_backward"] = static_cast<double>(prof.backward.ops) * per_step;
  state.counters["ops_optimizer"] = static_cast<double>(prof.optimizer.ops) * per_step;
  state.counters["dispatched_per_step"] =
      static_cast<double>(prof.forward.dispatched + prof.backward.dispatched + prof.optimizer.dispatched) * per_step;
  std::printf(
      "\n%s kernels, %lld profiled steps of %.0f samples: operators per step (forward %.0f, backward %.0f, "
      "optimizer %.0f; %.0f dispatched in all), %.2f MFLOP a sample, the costliest:\n",
      state.range(0) ? "fused" : "eager", static_cast<long long>(prof.steps),
      static_cast<double>(profiled_samples) * per_step, prof.forward.ops * per_step, prof.backward.ops * per_step,
      prof.optimizer.ops * per_step,
      (prof.forward.dispatched + prof.backward.dispatched + prof.optimizer.dispatched) * per_step,
      flops_per_sample / 1e6);
  std::printf("  %-58s %9s %9s %9s %9s\n", "operator", "calls", "ms", "us/call", "GFLOP/s");
  for (size_t i = 0; i < std::min<size_t>(12, prof.ops.size()); ++i) {
    const policy::OpTotals& o = prof.ops[i];
    std::string name = o.name;
    const std::string engine = "autograd::engine::evaluate_function: ";
    if (name.rfind(engine, 0) == 0) name = "backward: " + name.substr(engine.size());
    if (name.size() > 58) name = name.substr(0, 55) + "...";
    std::printf("  %-58s %9.1f %9.3f %9.1f %9.1f\n", name.c_str(), o.calls * per_step, o.seconds * 1e3 * per_step,
                o.seconds * 1e6 / std::max<int64_t>(1, o.calls), o.flops / std::max(1e-12, o.seconds) / 1e9);
  }
  policy::SetComputeThreads(before);
}
BENCHMARK(BM_LearnerTrainPhase)->Arg(0)->Arg(1)->ArgName("kernels")->Unit(benchmark::kSecond)->Iterations(1);

// What the prefetcher hides: reading, decoding and converting one such record.
void BM_LoadEpisode(benchmark::State& state) {
  const config::TrainConfig cfg = BenchTraining();
  BenchStore s("load_episode.log");
  s.GrowTo(cfg.policy, 40);
  size_t i = 0;
  const store::RecordContract contract = learner::TrainingContract(cfg);
  for (auto _ : state) benchmark::DoNotOptimize(learner::LoadEpisode(s.store, i++ % s.store.size(), contract));
}
BENCHMARK(BM_LoadEpisode)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// "VmRSS" or "VmHWM" from /proc/self/status, in MiB.
double ProcStatusMiB(const std::string& field) {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024.0;  // kB
  return 0;
}

// The learner's resident memory while its store grows 10x: one training pass over
// N = 20 records, then over 10N = 200 (the same policy and trainer). Before each
// pass the heap's free pages go back to the OS (malloc_trim: the trim threshold
// of core::TuneProcessForPolicy keeps them otherwise, also from earlier
// benchmarks) and the peak is reset (clear_refs 5); each pass reports VmRSS after
// it and VmHWM (the peak) during it.
void BM_TrainerRss(benchmark::State& state) {
  const config::TrainConfig cfg = BenchTraining();
  BenchStore s("trainer_rss.log");
  auto p = std::move(policy::Policy::Create(cfg.policy, 1)).value();
  learner::Trainer trainer(*p, cfg);
  auto pass = [&](size_t records, const std::string& tag) {
    s.GrowTo(cfg.policy, records);
    malloc_trim(0);
    std::ofstream("/proc/self/clear_refs") << "5";
    if (!trainer.TrainIteration(s.store, static_cast<int>(records)).ok()) std::abort();
    state.counters["rss_mib_" + tag] = ProcStatusMiB("VmRSS");
    state.counters["peak_mib_" + tag] = ProcStatusMiB("VmHWM");
  };
  for (auto _ : state) {
    pass(20, "n");
    pass(200, "10n");
  }
  state.counters["store_mib_10n"] = static_cast<double>(s.store.bytes()) / (1 << 20);
}
BENCHMARK(BM_TrainerRss)->Unit(benchmark::kSecond)->Iterations(1);

// The machine's sgemm rate through the BLAS LibTorch calls, on 1 and 2 threads: the
// peak the trainer's GFLOP/s is measured against. The trainer itself runs the BLAS
// on one thread (core::TuneProcessForPolicy), so the BLAS threads are restored after.
void BM_Sgemm(benchmark::State& state) {
  policy::SgemmProbe probe(static_cast<int>(state.range(0)));
  if (!core::SetBlasThreads(static_cast<int>(state.range(1)))) state.SkipWithError("the BLAS is not OpenBLAS");
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) probe.Run();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  state.counters["gflops"] = static_cast<double>(state.iterations()) * probe.flops() / seconds / 1e9;
  core::SetBlasThreads(1);
}
BENCHMARK(BM_Sgemm)
    ->Args({1024, 1})
    ->Args({2048, 1})
    ->Args({1024, 2})
    ->Args({2048, 2})
    ->ArgNames({"n", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

void BM_PolicyAct(benchmark::State& state) {
  const policy::PolicyConfig cfg;
  const int k = static_cast<int>(state.range(0));
  auto p = std::move(policy::Policy::Create(cfg, 1)).value();
  auto eps = SyntheticEpisodes(cfg, 1, 1);
  p->ResetStates(k);
  std::vector<int> envs(k), prev(k, 1);
  std::vector<float> depth(static_cast<size_t>(cfg.depth_size) * cfg.depth_size, 0.5f);
  std::vector<const float*> d(k, depth.data());
  std::vector<const uint8_t*> c(k, eps[0].rgb.data());
  for (int i = 0; i < k; ++i) {
    envs[i] = i;
    if (!p->StartEpisode(i, eps[0].tokens).ok()) std::abort();
  }
  core::Rng rng(2);
  for (auto _ : state) benchmark::DoNotOptimize(p->Act(envs, d, c, prev, true, &rng));
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * k, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PolicyAct)->Arg(1)->Arg(8)->Arg(32)->ArgName("batch")->Unit(benchmark::kMicrosecond)->MinTime(1.0);

// What an actor does with each weights version it takes (CPU default, one
// thread): path 0 imports the bytes (the apply alone, before the actors checked
// weights), 1 imports them into a scratch policy, checks they are finite and
// copies them into the acting policy (what the actor does now), 2 checks the
// same way and imports the bytes a second time.
void BM_ApplyWeights(benchmark::State& state) {
  const policy::PolicyConfig cfg;
  auto source = std::move(policy::Policy::Create(cfg, 1)).value();
  auto acting = std::move(policy::Policy::Create(cfg, 2)).value();
  auto scratch = std::move(policy::Policy::Create(cfg, 3)).value();
  const std::string bytes = source->ExportWeights();
  const int path = static_cast<int>(state.range(0));
  for (auto _ : state) {
    core::Status st;
    if (path == 0) {
      st = acting->ImportWeights(bytes);
    } else {
      st = scratch->ImportWeights(bytes);
      if (st.ok()) st = scratch->CheckFinite();
      if (st.ok()) st = path == 1 ? acting->CopyWeightsFrom(*scratch) : acting->ImportWeights(bytes);
    }
    if (!st.ok()) std::abort();
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
}
BENCHMARK(BM_ApplyWeights)->Arg(0)->Arg(1)->Arg(2)->ArgName("path")->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Collects every run so main can write bench-results.json.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) runs_.push_back(r);
    ConsoleReporter::ReportRuns(runs);
  }
  const std::vector<Run>& runs() const { return runs_; }

 private:
  std::vector<Run> runs_;
};

const char* ModeName(int m) {
  switch (static_cast<render::TraceMode>(m)) {
    case render::TraceMode::kSingle:
      return "single";
    case render::TraceMode::kPacket4:
      return "packet4";
    case render::TraceMode::kPacket8:
      return "packet8";
    case render::TraceMode::kPacket16:
      return "packet16";
    case render::TraceMode::kAuto:
      return "auto";
  }
  return "?";
}

nlohmann::json Results(const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
  std::map<std::string, double> c;  // "<benchmark name>:<counter>"
  for (const auto& r : runs)
    for (const auto& [k, v] : r.counters) c[r.benchmark_name() + ":" + k] = v.value;
  for (const auto& r : runs) {
    const double ms = r.GetAdjustedRealTime() * (r.time_unit == benchmark::kMillisecond ? 1.0 : 1e-3);
    c[r.benchmark_name() + ":ms"] = ms;
    c[r.benchmark_name() + ":us"] = ms * 1e3;
  }
  nlohmann::json out = nlohmann::json::array();
  auto add = [&](const std::string& name, const std::string& key, const std::string& unit,
                 const std::string& base_key = "") {
    if (!c.count(key)) return;
    nlohmann::json e = {{"name", name}, {"value", c[key]}, {"unit", unit}};
    if (!base_key.empty() && c.count(base_key) && c[base_key] > 0) {
      e["baseline"] = c[base_key];
      e["ratio"] = c[key] / c[base_key];
    }
    out.push_back(e);
  };
  for (int res : {128, 256}) {
    auto key = [&](int mode, const char* counter) {
      return "BM_Render/mode:" + std::to_string(mode) + "/res:" + std::to_string(res) + "/min_time:1.000:" + counter;
    };
    const int single = static_cast<int>(render::TraceMode::kSingle);
    for (int mode : {1, 0, 2}) {  // packet8 (default), packet4, packet16
      std::string tag = "render_" + std::to_string(res) + "_" + ModeName(mode);
      add(tag + "_frames_per_s", key(mode, "frames_per_s"), "frames/s", key(single, "frames_per_s"));
      add(tag + "_mrays_per_s", key(mode, "mrays_per_s"), "Mrays/s", key(single, "mrays_per_s"));
    }
    add("render_" + std::to_string(res) + "_single_frames_per_s", key(single, "frames_per_s"), "frames/s");
  }
  add("sim_step_128_rgbd_steps_per_s", "BM_SimStep/mode:1/min_time:1.000:steps_per_s", "steps/s",
      "BM_SimStep/mode:3/min_time:1.000:steps_per_s");
  add("geodesic_distance_median_us", "BM_GeodesicDistance/iterations:20000:median_us", "us");
  add("geodesic_distance_p99_us", "BM_GeodesicDistance/iterations:20000:p99_us", "us");
  add("shortest_path_median_us", "BM_ShortestPath/iterations:20000:median_us", "us");
  add("shortest_path_p99_us", "BM_ShortestPath/iterations:20000:p99_us", "us");
  add("navmesh_cache_load_ms", "BM_NavmeshCacheLoad/min_time:1.000:ms", "ms", "BM_NavmeshBuild/min_time:1.000:ms");
  add("navmesh_build_ms", "BM_NavmeshBuild/min_time:1.000:ms", "ms");
  add("train_cpu_default_samples_per_s", "BM_TrainStep/paper:0/min_time:3.000:samples_per_s", "samples/s");
  add("train_paper_size_samples_per_s", "BM_TrainStep/paper:1/iterations:2:samples_per_s", "samples/s");
  // Training from the store through the prefetcher against the in-memory batch (baseline).
  add("train_from_store_samples_per_s", "BM_TrainFromStore/min_time:3.000:samples_per_s", "samples/s",
      "BM_TrainStep/paper:0/min_time:3.000:samples_per_s");
  // The same 40 episodes in memory, and the store path against them (the pipeline alone).
  add("train_in_memory_40_samples_per_s", "BM_TrainInMemory40/min_time:3.000:samples_per_s", "samples/s",
      "BM_TrainStep/paper:0/min_time:3.000:samples_per_s");
  add("train_from_store_vs_in_memory_40_samples_per_s", "BM_TrainFromStore/min_time:3.000:samples_per_s", "samples/s",
      "BM_TrainInMemory40/min_time:3.000:samples_per_s");
  add("train_from_store_input_wait_ms_per_batch", "BM_TrainFromStore/min_time:3.000:input_wait_ms_per_batch", "ms");
  add("load_episode_ms", "BM_LoadEpisode/min_time:1.000:ms", "ms");
  // The trainer's resident memory after a pass over 10N records against N (baseline).
  add("trainer_rss_10n_mib", "BM_TrainerRss/iterations:1:rss_mib_10n", "MiB", "BM_TrainerRss/iterations:1:rss_mib_n");
  add("trainer_peak_rss_10n_mib", "BM_TrainerRss/iterations:1:peak_mib_10n", "MiB",
      "BM_TrainerRss/iterations:1:peak_mib_n");
  // Mixed episode lengths against equal ones (baseline): what padding costs.
  add("train_cpu_default_mixed_lengths_samples_per_s", "BM_TrainStepMixedLengths/min_time:3.000:samples_per_s",
      "samples/s", "BM_TrainStep/paper:0/min_time:3.000:samples_per_s");
  // The trainer's arithmetic rate against the sgemm peak on both cores (baseline):
  // ratio = the fraction of peak.
  auto sgemm = [](int n, int threads) {
    return "BM_Sgemm/n:" + std::to_string(n) + "/threads:" + std::to_string(threads) + "/min_time:2.000:gflops";
  };
  for (int threads : {1, 2})
    for (int n : {1024, 2048})
      add("sgemm_" + std::to_string(n) + "_" + std::to_string(threads) + "thread_gflops", sgemm(n, threads), "GFLOP/s");
  add("train_cpu_default_gflops", "BM_TrainStep/paper:0/min_time:3.000:gflops", "GFLOP/s", sgemm(2048, 2));
  add("train_paper_size_gflops", "BM_TrainStep/paper:1/iterations:2:gflops", "GFLOP/s", sgemm(2048, 2));
  // Applying a weights version: checked and copied (the actor's path) and checked
  // and imported again, each against the import alone (baseline).
  add("weights_apply_import_ms", "BM_ApplyWeights/path:0/min_time:1.000:ms", "ms");
  add("weights_apply_checked_copy_ms", "BM_ApplyWeights/path:1/min_time:1.000:ms", "ms",
      "BM_ApplyWeights/path:0/min_time:1.000:ms");
  add("weights_apply_checked_import_ms", "BM_ApplyWeights/path:2/min_time:1.000:ms", "ms",
      "BM_ApplyWeights/path:0/min_time:1.000:ms");
  // Batched inference against batch 1 (baseline): the gain of one forward pass for K envs.
  for (int k : {1, 8, 32})
    add("policy_act_batch" + std::to_string(k) + "_steps_per_s",
        "BM_PolicyAct/batch:" + std::to_string(k) + "/min_time:1.000:steps_per_s", "steps/s",
        k == 1 ? "" : "BM_PolicyAct/batch:1/min_time:1.000:steps_per_s");
  // The learner's training phase at the experiment preset's model size: two
  // threads against one at the same batch, and the four-hour recipe (batch 16,
  // both cores, frozen pretrained encoders) against the hour preset's (batch 5,
  // one thread) as it trained before.
  auto phase = [](int batch, int threads, int frozen) {
    return "BM_TrainPhase/batch:" + std::to_string(batch) + "/threads:" + std::to_string(threads) +
           "/frozen:" + std::to_string(frozen) + "/min_time:3.000:samples_per_s";
  };
  for (int batch : {5, 16}) {
    const std::string b = "train_phase_batch" + std::to_string(batch);
    add(b + "_1thread_samples_per_s", phase(batch, 1, 0), "samples/s");
    add(b + "_2threads_samples_per_s", phase(batch, 2, 0), "samples/s", phase(batch, 1, 0));
  }
  add("train_phase_recipe_samples_per_s", phase(16, 2, 1), "samples/s", phase(5, 1, 0));
  // The learner's training phase at the default preset: the fused kernels against
  // the eager modules (baseline) in the same run; each one's achieved GFLOP/s
  // against the sgemm peak on as many threads (ratio: the fraction of peak); the
  // padding the eager path computes (fused: none).
  const std::string learner = "BM_LearnerTrainPhase/kernels:";
  const std::string peak = sgemm(2048, std::thread::hardware_concurrency() > 1 ? 2 : 1);  // BM_Sgemm runs 1 and 2
  add("learner_train_phase_fused_samples_per_s", learner + "1/iterations:1:samples_per_s", "samples/s",
      learner + "0/iterations:1:samples_per_s");
  add("learner_train_phase_eager_samples_per_s", learner + "0/iterations:1:samples_per_s", "samples/s");
  for (const char* k : {"fused", "eager"}) {
    const std::string key = learner + (std::string(k) == "fused" ? "1" : "0") + "/iterations:1:";
    add(std::string("learner_train_phase_") + k + "_gflops", key + "gflops", "GFLOP/s", peak);
    add(std::string("learner_train_phase_") + k + "_mflop_per_sample", key + "mflop_per_sample", "MFLOP");
    add(std::string("learner_train_phase_") + k + "_ops_per_step_forward", key + "ops_forward", "ops");
    add(std::string("learner_train_phase_") + k + "_ops_per_step_backward", key + "ops_backward", "ops");
    add(std::string("learner_train_phase_") + k + "_ops_per_step_optimizer", key + "ops_optimizer", "ops");
    add(std::string("learner_train_phase_") + k + "_padding_share", key + "padding", "fraction");
  }
  // The feature cache against the same passes without it (baseline).
  add("train_feature_cache_samples_per_s", "BM_TrainFeatureCache/cache:1/min_time:10.000:samples_per_s", "samples/s",
      "BM_TrainFeatureCache/cache:0/min_time:10.000:samples_per_s");
  // Label cost against one simulator step (baseline): the budget is 20% of a step.
  const std::string sim_us = "BM_SimStep/mode:1/min_time:1.000:us";
  const char* oracle_names[] = {"goal", "law_pano", "law_step", "law_4"};
  for (int k = 0; k < 4; ++k)
    add(std::string("label_") + oracle_names[k] + "_us",
        "BM_OracleLabel/oracle:" + std::to_string(k) + "/min_time:1.000:us", "us", sim_us);
  return out;
}

}  // namespace
}  // namespace law

int main(int argc, char** argv) {
  law::core::UsePassiveOpenMp(argv);
  law::core::TuneProcessForPolicy();  // as in `law` (see process.h)
  std::string results = "build/bench-results.json";
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--results=", 10) == 0)
      results = argv[i] + 10;
    else
      args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  law::CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  auto json = law::Results(reporter.runs());
  auto st = law::core::WriteFileAtomic(results, json.dump(2) + "\n");
  if (!st.ok()) {
    std::fprintf(stderr, "error: %s\n", st.ToString().c_str());
    return 1;
  }
  std::fprintf(stderr, "wrote %s (%zu figures)\n", results.c_str(), json.size());
  benchmark::Shutdown();
  return 0;
}
