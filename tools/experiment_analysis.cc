#include "tools/experiment_analysis.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "common/core/fileio.h"
#include "common/core/thread_pool.h"
#include "common/datagen/generator.h"

namespace law::tools::experiment {
namespace {

using core::Result;
using core::Status;

// Sort key of a supervision name (see Supervisions()).
std::pair<double, std::string> DensityKey(const std::string& s) {
  if (s == "goal") return {1, s};
  if (s == "law-pano") return {6, s};
  if (s == "law-step") return {1e9, s};
  if (s.rfind("law-", 0) == 0) {
    const std::string n = s.substr(4);
    if (!n.empty() && std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; }) && n.size() < 9)
      return {std::stod(n), s};
  }
  return {2e9, s};
}

}  // namespace

const char* Label(Metric m) {
  static constexpr const char* kLabels[kNumMetrics] = {"TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "WA"};
  return kLabels[static_cast<int>(m)];
}

double Value(const metrics::EpisodeMetrics& m, Metric k) {
  switch (k) {
    case Metric::kTl:
      return m.tl;
    case Metric::kNe:
      return m.ne;
    case Metric::kOs:
      return m.os;
    case Metric::kSr:
      return m.success;
    case Metric::kSpl:
      return m.spl;
    case Metric::kNdtw:
      return m.ndtw;
    case Metric::kSdtw:
      return m.sdtw;
    case Metric::kWa:
      return m.wa;
  }
  return NAN;
}

bool LowerIsBetter(Metric m) { return m == Metric::kTl || m == Metric::kNe; }

MetricValues MeansOf(const Results& r) {
  std::vector<metrics::EpisodeMetrics> ms;
  for (const auto& o : r.episodes)
    if (!o.error) ms.push_back(o.m);
  MetricValues v;
  v.fill(NAN);
  if (ms.empty()) return v;
  const auto a = metrics::Aggregate(ms);
  v = {a.tl, a.ne, a.os, a.success, a.spl, a.ndtw, a.sdtw, a.wa};  // in kMetrics' order
  return v;
}

std::vector<const Run*> RunsOf(const Experiment& x, const std::string& dataset, const std::string& supervision) {
  std::vector<const Run*> out;
  for (const auto& r : x.runs)
    if (r.dataset == dataset && r.supervision == supervision) out.push_back(&r);
  std::sort(out.begin(), out.end(), [](const Run* a, const Run* b) { return a->seed < b->seed; });
  return out;
}

const Eval* FinalEval(const Run& run, const std::string& split) {
  const Eval* best = nullptr;
  for (const auto& e : run.evals) {
    if (e.split != split) continue;
    if (run.selected_iteration >= 0) {
      if (e.iteration == run.selected_iteration) return &e;
    } else if (!best || e.iteration > best->iteration) {
      best = &e;
    }
  }
  return best;
}

std::vector<std::string> Supervisions(const Experiment& x, const std::string& dataset) {
  std::set<std::string> names;
  for (const auto& r : x.runs)
    if (r.dataset == dataset) names.insert(r.supervision);
  std::vector<std::string> out(names.begin(), names.end());
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return DensityKey(a) < DensityKey(b); });
  return out;
}

Ends EndsOf(const Results& r, float near) {
  Ends e;
  double progress = 0;
  int failures = 0;
  for (const auto& o : r.episodes) {
    if (o.error || !std::isfinite(o.m.route_distance)) continue;
    ++e.n;
    e.no_stop += !o.stopped;
    if (o.m.success) {
      ++e.success;
      continue;
    }
    if (o.m.os)
      ++e.passed;
    else if (o.m.route_distance < near)
      ++e.on_route;
    else
      ++e.off_route;
    progress += o.m.route_progress;
    ++failures;
  }
  if (e.n == 0) return e;
  for (double* v : {&e.success, &e.passed, &e.on_route, &e.off_route, &e.no_stop}) *v /= e.n;
  if (failures) e.failure_progress = progress / failures;
  return e;
}

SeedSummary SummariseFinal(const std::vector<const Run*>& runs, const std::string& split) {
  SeedSummary s;
  std::array<std::vector<double>, kNumMetrics> per_seed;
  for (const Run* r : runs) {
    const Eval* e = FinalEval(*r, split);
    if (!e) continue;
    s.seeds.push_back(r->seed);
    s.iterations.push_back(e->iteration);
    const int errors = e->results.errors();
    s.episodes.push_back(static_cast<int>(e->results.episodes.size()) - errors);
    s.errors += errors;
    const MetricValues m = MeansOf(e->results);
    for (int k = 0; k < kNumMetrics; ++k) per_seed[k].push_back(m[k]);
  }
  for (int k = 0; k < kNumMetrics; ++k) s.metrics[k] = eval::MeanWithInterval(per_seed[k]);
  return s;
}

Result<Pairing> PairBySeed(const std::vector<const Run*>& a, const std::vector<const Run*>& b, const std::string& split,
                           double scale_a) {
  struct Sums {
    int n = 0;
    MetricValues a{}, b{};
  };
  std::map<std::string, Sums> sums;
  Pairing p;
  for (const Run* ra : a)
    for (const Run* rb : b) {
      if (ra->seed != rb->seed) continue;
      const Eval *ea = FinalEval(*ra, split), *eb = FinalEval(*rb, split);
      if (!ea || !eb) continue;
      const Results &x = ea->results, &y = eb->results;
      auto only_in = [](const Results& in, const Results& other) -> std::optional<std::string> {
        for (const auto& o : in.episodes)
          if (!other.Find(o.episode_id)) return o.episode_id;
        return std::nullopt;
      };
      auto missing = only_in(x, y);
      const std::string* where = &x.path;
      if (!missing) {
        missing = only_in(y, x);
        where = &y.path;
      }
      if (missing)
        return Status::InvalidArgument(
            "paired runs of {} seed {} hold different episodes: {} ({} episodes) and {} ({} episodes); episode '{}' "
            "is only in {}",
            split, ra->seed, x.path, x.episodes.size(), y.path, y.episodes.size(), *missing, *where);
      p.seeds.push_back(ra->seed);
      p.files.emplace_back(x.path, y.path);
      auto& diffs = p.per_seed.emplace_back();
      for (const auto& oa : x.episodes) {
        const Outcome* ob = y.Find(oa.episode_id);
        if (oa.error || ob->error) {
          ++p.dropped;
          continue;
        }
        Sums& s = sums[oa.episode_id];
        ++s.n;
        MetricValues& d = diffs[oa.episode_id];
        for (int k = 0; k < kNumMetrics; ++k) {
          s.a[k] += Value(oa.m, kMetrics[k]);
          s.b[k] += Value(ob->m, kMetrics[k]);
          d[k] = Value(ob->m, kMetrics[k]) - scale_a * Value(oa.m, kMetrics[k]);
        }
      }
    }
  for (const auto& [id, s] : sums) {
    PairedEpisode e;
    e.episode_id = id;
    e.seeds = s.n;
    for (int k = 0; k < kNumMetrics; ++k) {
      e.a[k] = s.a[k] / s.n;
      e.b[k] = s.b[k] / s.n;
    }
    p.episodes.push_back(std::move(e));
  }
  return p;
}

Comparison Compare(const Pairing& p, Metric m, int resamples, uint64_t seed) {
  Comparison c;
  c.metric = m;
  const int k = static_cast<int>(m);
  std::vector<double> d;
  double sa = 0, sb = 0;
  for (const auto& e : p.episodes) {
    d.push_back(e.b[k] - e.a[k]);
    sa += e.a[k];
    sb += e.b[k];
  }
  c.mean_a = d.empty() ? NAN : sa / d.size();
  c.mean_b = d.empty() ? NAN : sb / d.size();
  c.difference = eval::BootstrapMean(d, resamples, seed);
  return c;
}

ClusteredDifference CompareClustered(const Pairing& p, Metric m, const std::map<std::string, std::string>& house_of,
                                     int resamples, uint64_t seed) {
  ClusteredDifference r;
  const int k = static_cast<int>(m);
  std::vector<std::string> ids;
  for (const auto& e : p.episodes) {
    bool everywhere = house_of.count(e.episode_id) > 0;
    for (const auto& s : p.per_seed) everywhere = everywhere && s.count(e.episode_id) > 0;
    if (everywhere)
      ids.push_back(e.episode_id);
    else
      ++r.left_out;
  }
  std::map<std::string, int> house_index;
  std::vector<int> cluster;
  for (const auto& id : ids)
    cluster.push_back(house_index.emplace(house_of.at(id), static_cast<int>(house_index.size())).first->second);
  r.houses = static_cast<int>(house_index.size());
  std::vector<std::vector<double>> values;
  std::vector<double> seed_means;
  for (const auto& s : p.per_seed) {
    auto& v = values.emplace_back();
    double sum = 0;
    for (const auto& id : ids) {
      v.push_back(s.at(id)[k]);
      sum += v.back();
    }
    if (!ids.empty()) seed_means.push_back(sum / static_cast<double>(ids.size()));
  }
  r.clustered = eval::ClusteredBootstrapMean(values, cluster, resamples, seed);
  r.seeds = eval::MeanWithInterval(seed_means);
  return r;
}

std::map<std::string, std::string> HousesOf(const Experiment& x, const Dataset& d, const std::string& split) {
  std::map<std::string, std::string> out;
  if (auto s = episodes::LoadSplit(d.data_dir, split); s.ok()) {
    for (const auto& e : s->data.episodes) out[e.episode_id] = e.scene_id;
    return out;
  }
  if (x.derived_path.empty()) return out;
  auto text = core::ReadMaybeGzip(x.derived_path);
  if (!text.ok()) return out;
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains(d.name) || !j[d.name].is_object()) return out;
  const auto it = j[d.name].find("scene_of/" + split);
  if (it == j[d.name].end() || !it->is_object()) return out;
  for (const auto& [id, v] : it->items())
    if (v.is_string()) out[id] = v.get<std::string>();
  return out;
}

PowerEstimate EstimatePower(const Pairing& pilot, Metric m, const std::map<std::string, std::string>& house_of,
                            const PowerDesign& design, int resamples, uint64_t seed) {
  PowerEstimate e;
  e.metric = m;
  const int k = static_cast<int>(m);
  std::vector<std::string> ids;
  for (const auto& ep : pilot.episodes) {
    bool everywhere = house_of.count(ep.episode_id) > 0;
    for (const auto& s : pilot.per_seed) everywhere = everywhere && s.count(ep.episode_id) > 0;
    if (everywhere) ids.push_back(ep.episode_id);
  }
  std::map<std::string, int> house_index;
  std::vector<int> cluster;
  for (const auto& id : ids)
    cluster.push_back(house_index.emplace(house_of.at(id), static_cast<int>(house_index.size())).first->second);
  std::vector<std::vector<double>> values;
  for (const auto& s : pilot.per_seed) {
    auto& v = values.emplace_back();
    for (const auto& id : ids) v.push_back(s.at(id)[k]);
  }
  e.components = eval::EstimateVarianceComponents(values, cluster);
  e.pilot_difference = e.components.mean;
  e.pilot_houses = static_cast<double>(house_index.size());
  e.pilot_per_house = e.pilot_houses > 0 ? static_cast<double>(ids.size()) / e.pilot_houses : 0;
  if (!std::isfinite(e.components.residual)) return e;
  e.se_pilot = std::sqrt(e.components.MeanVariance(e.components.seeds, e.components.clusters, e.pilot_per_house));
  const eval::BootstrapInterval b = eval::ClusteredBootstrapMean(values, cluster, resamples, seed);
  e.se_pilot_bootstrap = (b.hi - b.lo) / (2 * eval::NormalQuantile(0.975));
  e.se_design = std::sqrt(e.components.MeanVariance(design.seeds, design.houses, design.episodes_per_house));
  const int per_house = static_cast<int>(std::lround(design.episodes_per_house));
  const int draws = 4, sim_resamples = std::min(resamples, 2000);
  e.se_pilot_simulated =
      eval::SimulatedClusteredBootstrapSe(e.components, e.components.seeds, e.components.clusters,
                                          static_cast<int>(std::lround(e.pilot_per_house)), sim_resamples, draws, seed);
  e.se_design_bootstrap = eval::SimulatedClusteredBootstrapSe(e.components, design.seeds, design.houses, per_house,
                                                              sim_resamples, draws, seed);
  e.mde = eval::MinimumDetectableDifference(e.se_design_bootstrap, design.alpha, design.power);
  e.mde_holm = eval::MinimumDetectableDifference(e.se_design_bootstrap, design.alpha / design.tests, design.power);
  return e;
}

eval::SignTest SignTestOf(const Pairing& p, Metric m) {
  const int k = static_cast<int>(m);
  std::vector<double> d;
  for (const auto& e : p.episodes) d.push_back(e.b[k] - e.a[k]);
  return eval::SignTestOf(d);
}

std::vector<Bin> MakeBins(const std::vector<double>& values, const std::vector<double>& edges, int min_count) {
  std::vector<Bin> bins;
  for (size_t i = 0; i + 1 < edges.size(); ++i) bins.push_back({edges[i], edges[i + 1], i + 2 == edges.size(), {}});
  if (bins.empty()) return bins;
  for (size_t v = 0; v < values.size(); ++v) {
    size_t i = 0;
    while (i + 1 < bins.size() && values[v] >= bins[i].hi) ++i;  // below the first edge: the first bin
    bins[i].members.push_back(v);
  }
  while (bins.size() > 1) {
    size_t worst = bins.size();
    for (size_t i = 0; i < bins.size(); ++i)
      if (static_cast<int>(bins[i].members.size()) < min_count &&
          (worst == bins.size() || bins[i].members.size() < bins[worst].members.size()))
        worst = i;
    if (worst == bins.size()) break;
    size_t other;
    if (worst == 0)
      other = 1;
    else if (worst + 1 == bins.size())
      other = worst - 1;
    else
      other = bins[worst - 1].members.size() <= bins[worst + 1].members.size() ? worst - 1 : worst + 1;
    const size_t lo = std::min(worst, other), hi = std::max(worst, other);
    bins[lo].hi = bins[hi].hi;
    bins[lo].closed = bins[hi].closed;
    bins[lo].members.insert(bins[lo].members.end(), bins[hi].members.begin(), bins[hi].members.end());
    bins.erase(bins.begin() + static_cast<std::ptrdiff_t>(hi));
  }
  return bins;
}

std::string BinLabel(const Bin& b) { return fmt::format("[{:.2f}, {:.2f}{}", b.lo, b.hi, b.closed ? "]" : ")"); }

Result<std::map<std::string, double>> ShortestPathNdtws(const episodes::Split& split, sim::WorldCache& worlds,
                                                        int threads, int* failed) {
  std::vector<const episodes::Episode*> eps;
  std::vector<std::shared_ptr<const sim::World>> world;
  for (const auto& e : split.data.episodes) {
    if (!split.Gt(e.episode_id)) continue;
    auto w = worlds.Get(e.scene_id);
    if (!w.ok()) return w.status().WithContext("episode " + e.episode_id);
    eps.push_back(&e);
    world.push_back(*w);
  }
  std::vector<std::optional<double>> v(eps.size());
  core::ThreadPool pool(threads);
  pool.ParallelFor(static_cast<int>(eps.size()), [&](int i) {
    auto r = datagen::ShortestPathNdtw(world[i], *eps[i], *split.Gt(eps[i]->episode_id));
    if (r.ok()) v[i] = *r;
  });
  std::map<std::string, double> out;
  *failed = 0;
  for (size_t i = 0; i < eps.size(); ++i) {
    if (v[i])
      out[eps[i]->episode_id] = *v[i];
    else
      ++*failed;
  }
  return out;
}

std::vector<bool> FollowedSubInstructions(const episodes::Episode& ep, const std::vector<geometry::Vec3>& positions,
                                          const metrics::GeodesicFn& geodesic, float threshold) {
  std::vector<bool> followed;
  size_t from = 0;
  for (const auto& s : ep.sub_instructions) {
    bool hit = false;
    if (s.end_waypoint >= 0 && s.end_waypoint < static_cast<int>(ep.reference_path.size())) {
      const geometry::Vec3& w = ep.reference_path[s.end_waypoint];
      for (size_t j = from; j < positions.size() && !hit; ++j)
        if ((positions[j] - w).norm() < threshold && geodesic(positions[j], w) < threshold) {
          hit = true;
          from = j;
        }
    }
    followed.push_back(hit);
  }
  return followed;
}

}  // namespace law::tools::experiment
