// What `law experiment-report` computes from an experiment (tools/experiment.h):
// each run's final checkpoint, means over seeds, episodes paired between two
// supervisions, bins of episodes by nDTW(shortest path, reference), and which
// sub-instructions an agent's path followed.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "common/episodes/episode.h"
#include "common/eval/stats.h"
#include "common/sim/world_cache.h"
#include "tools/experiment.h"

namespace law::tools::experiment {

enum class Metric { kTl, kNe, kOs, kSr, kSpl, kNdtw, kSdtw, kWa };
inline constexpr int kNumMetrics = 8;
inline constexpr Metric kMetrics[kNumMetrics] = {Metric::kTl,  Metric::kNe,   Metric::kOs,   Metric::kSr,
                                                 Metric::kSpl, Metric::kNdtw, Metric::kSdtw, Metric::kWa};
const char* Label(Metric m);  // TL NE OS SR SPL nDTW SDTW WA
double Value(const metrics::EpisodeMetrics& m, Metric k);
bool LowerIsBetter(Metric m);                          // TL, NE
using MetricValues = std::array<double, kNumMetrics>;  // indexed by static_cast<int>(Metric)

// Means over the episodes without an error, as `law eval` summarises them
// (metrics::Aggregate: NE over its finite values).
MetricValues MeansOf(const Results& r);

// The runs of `dataset` with `supervision`, by seed.
std::vector<const Run*> RunsOf(const Experiment& x, const std::string& dataset, const std::string& supervision);
// The run's reported eval of `split`: that of its selected checkpoint when it
// has one (chosen on another split), else the highest iteration's; or null.
const Eval* FinalEval(const Run& run, const std::string& split);
// The supervisions run on `dataset` from sparse to dense as the paper orders its
// ablation: goal (#1), law-N by N with law-pano as #6 (the paper's "pano(6)"),
// law-step, then any other name alphabetically.
std::vector<std::string> Supervisions(const Experiment& x, const std::string& dataset);

// One supervision on one split at the final checkpoint of each seed.
struct SeedSummary {
  std::vector<int> seeds;           // the runs with an eval of the split
  std::vector<int64_t> iterations;  // their final iterations
  std::vector<int> episodes;        // episodes scored (without an error) per seed
  int errors = 0;                   // episodes with an error, over the seeds
  // Over seeds of each seed's mean (Student t interval; none for one seed).
  std::array<eval::MeanInterval, kNumMetrics> metrics;
};
SeedSummary SummariseFinal(const std::vector<const Run*>& runs, const std::string& split);

// How the episodes of one results file ended, as shares of those scored that
// carry route_distance (results written before it have none: n = 0): a success;
// else within `near` (the success distance) of the goal at some step ("passed
// the goal"); else ending within `near` of the route ("short, on the route") or
// farther ("off the route"). no_stop: of all of them, the share that never
// called STOP; failure_progress: the mean route_progress of the failures.
struct Ends {
  int n = 0;
  double success = 0, passed = 0, on_route = 0, off_route = 0, no_stop = 0;
  double failure_progress = NAN;
};
Ends EndsOf(const Results& r, float near);

// Supervision a against b on one split: seed k of a with seed k of b (final
// checkpoints), each episode's metrics averaged over the seeds both have.
struct PairedEpisode {
  std::string episode_id;
  int seeds = 0;
  MetricValues a{}, b{};
};
struct Pairing {
  std::vector<int> seeds;                                  // seeds both supervisions have (with an eval of the split)
  std::vector<std::pair<std::string, std::string>> files;  // (a, b) results file per seed
  std::vector<PairedEpisode> episodes;                     // sorted by episode_id
  int dropped = 0;  // (episode, seed) pairs left out because either run has an error there
  // Per paired seed (as `seeds`), each episode's b - a (episodes with an error in either run left out).
  std::vector<std::map<std::string, MetricValues>> per_seed;
};
// An error when a seed's two results files hold different episodes (naming
// both files, their sizes and an episode only one has). With `scale_a` the
// per-seed differences are b - scale_a * a (a contrast such as "b against 80% of
// a"); the per-episode means are unscaled.
core::Result<Pairing> PairBySeed(const std::vector<const Run*>& a, const std::vector<const Run*>& b,
                                 const std::string& split, double scale_a = 1.0);

struct Comparison {
  Metric metric = Metric::kSr;
  double mean_a = 0, mean_b = 0;
  eval::BootstrapInterval difference;  // paired bootstrap of b - a over episodes
};
// Every metric's comparison uses the same resampled episodes (the same seed).
Comparison Compare(const Pairing& p, Metric m, int resamples, uint64_t seed);

// b - a over seeds and episodes with every source of noise resampled
// (eval::ClusteredBootstrapMean: seeds, houses, episodes within a house), on the
// episodes every paired seed has and `house_of` names; beside it the Student t
// interval over the seeds' mean differences.
struct ClusteredDifference {
  eval::BootstrapInterval clustered;
  eval::MeanInterval seeds;
  int houses = 0;
  int left_out = 0;  // paired episodes not in every seed, or of no known house
};
ClusteredDifference CompareClustered(const Pairing& p, Metric m, const std::map<std::string, std::string>& house_of,
                                     int resamples, uint64_t seed);
// The houses (scene ids) of a split's episodes: from the dataset's split when it
// is there, else from the derived file's "scene_of/SPLIT" (what `law
// experiment-report --write-derived` kept of it). Empty when neither has them.
std::map<std::string, std::string> HousesOf(const Experiment& x, const Dataset& d, const std::string& split);

// What a pilot experiment says of a larger one's power: the variance
// components of b - a (eval::EstimateVarianceComponents) on the pilot's paired
// seeds x episodes (those every seed has, of a known house), the standard error
// of the mean difference they give at the pilot's own design beside the
// clustered bootstrap's there (the check that the components describe it), and
// at the planned design; the minimum detectable difference at `alpha` (one
// test) and at alpha / tests (Holm's first step over `tests` of them).
struct PowerDesign {
  int seeds = 8, houses = 100;
  double episodes_per_house = 20;
  double alpha = 0.05, power = 0.8;
  int tests = 3;
};
struct PowerEstimate {
  Metric metric = Metric::kSr;
  eval::VarianceComponents components;
  double pilot_houses = 0, pilot_per_house = 0;
  // The components' standard errors of the mean difference, at the pilot's design
  // and the planned one; the clustered bootstrap's (the pre-registered analysis)
  // on the pilot, simulated at the pilot's design (their agreement checks the
  // simulation) and at the planned one. The minimum detectable differences are
  // the analysis's: from se_design_bootstrap.
  double se_pilot = NAN, se_design = NAN;
  double se_pilot_bootstrap = NAN, se_pilot_simulated = NAN, se_design_bootstrap = NAN;
  double mde = NAN, mde_holm = NAN;
  double pilot_difference = NAN;
};
PowerEstimate EstimatePower(const Pairing& pilot, Metric m, const std::map<std::string, std::string>& house_of,
                            const PowerDesign& design, int resamples, uint64_t seed);

// Sign test on the per-episode b - a of a metric (ties dropped).
eval::SignTest SignTestOf(const Pairing& p, Metric m);

// Episodes grouped by a value in [0, 1]: the bins between `edges` (the last one
// closed), neighbours merged while a bin holds fewer than `min_count` values
// (the emptiest bin with its emptier neighbour) and more than one bin is left.
struct Bin {
  double lo = 0, hi = 1;
  bool closed = false;          // [lo, hi] rather than [lo, hi)
  std::vector<size_t> members;  // indices into the values
};
std::vector<Bin> MakeBins(const std::vector<double>& values, const std::vector<double>& edges, int min_count);
std::string BinLabel(const Bin& b);  // "[0.60, 0.70)"

// nDTW(shortest path, reference) (datagen::ShortestPathNdtw) of each episode of
// the split that has ground truth, by episode_id; *failed counts the episodes
// whose shortest path could not be followed. A scene that does not load is an error.
core::Result<std::map<std::string, double>> ShortestPathNdtws(const episodes::Split& split, sim::WorldCache& worlds,
                                                              int threads, int* failed);

// Whether the agent followed each sub-instruction, in order: sub-instruction i
// is followed when a position at or after where the last followed one was
// reached comes within `threshold` of its end waypoint (Euclidean and geodesic,
// as WA counts a waypoint); a missed one does not move that point.
std::vector<bool> FollowedSubInstructions(const episodes::Episode& ep, const std::vector<geometry::Vec3>& positions,
                                          const metrics::GeodesicFn& geodesic, float threshold = 0.5f);

}  // namespace law::tools::experiment
