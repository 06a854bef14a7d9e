// The report's tables and words: what was run, the datasets, the main table,
// the paired comparison and the ablation (sections 1, 2, 3, 4, 6).
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <optional>
#include <set>

#include "common/metrics/metrics.h"
#include "tools/experiment_report.h"
#include "tools/paper_results.h"

namespace law::tools::experiment {
namespace {

namespace fs = std::filesystem;
using core::Result;
using core::Status;

// An oracle "strays" when it fails or its nDTW is below this: the threshold
// `law dataset gen` counts strays with (GeneratorOptions::validate_min_ndtw).
constexpr double kStrayNdtw = 0.85;

std::string Duration(double s) {
  if (!std::isfinite(s)) return "—";
  const long t = std::lround(s);
  if (t >= 3600) return fmt::format("{} h {:02d} min ({:.0f} s)", t / 3600, (t % 3600) / 60, s);
  if (t >= 60) return fmt::format("{} min {:02d} s", t / 60, t % 60);
  return fmt::format("{:.1f} s", s);
}

std::string Relative(const std::string& path, const std::string& base) {
  std::error_code ec;
  auto r = fs::relative(path, base, ec);
  return ec || r.empty() ? path : r.string();
}

std::string Range(const std::vector<int64_t>& v) {
  if (v.empty()) return "—";
  auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *lo == *hi ? std::to_string(*lo) : fmt::format("{}–{}", *lo, *hi);
}

std::string Range(const std::vector<int>& v) { return Range(std::vector<int64_t>(v.begin(), v.end())); }

// "| first columns | TL↓ | ... | WA↑ | trailing |" and its alignment row; the
// first two columns are left-aligned, the rest right-aligned.
std::string MetricHeader(const std::vector<std::string>& first, const std::vector<std::string>& trailing = {}) {
  std::string h = "|", sep = "|";
  for (size_t i = 0; i < first.size(); ++i) {
    h += " " + first[i] + " |";
    sep += i < 2 ? "---|" : "---:|";
  }
  for (Metric m : kMetrics) {
    h += fmt::format(" {}{} |", Label(m), LowerIsBetter(m) ? "↓" : "↑");
    sep += "---:|";
  }
  for (const auto& t : trailing) {
    h += " " + t + " |";
    sep += "---:|";
  }
  return h + "\n" + sep + "\n";
}

std::string PaperCells(const PaperRow* row, const std::string& split) {
  std::string s;
  for (int k = 0; k < kNumMetrics; ++k) {
    if (!row) {
      s += " — |";
      continue;
    }
    const double v = split == "val_seen" ? row->val_seen[k] : row->val_unseen[k];
    s += fmt::format(" {:.2f} |", v);
  }
  return s;
}

std::string SeedsCell(const SeedSummary& s) {
  if (s.seeds.empty()) return "0";
  return s.seeds.size() == 1 ? "1 seed" : std::to_string(s.seeds.size());
}

std::string OurCells(const SeedSummary& s) {
  std::string out;
  for (int k = 0; k < kNumMetrics; ++k) out += fmt::format(" {} |", FormatMean(s.metrics[k], kMetrics[k]));
  return out;
}

// Episodes of a split: from the stats when given, else counted in the split's file.
std::string SplitSize(ReportContext& ctx, const Dataset& d, const std::string& split, std::string* source) {
  if (auto it = d.stats.find(split); it != d.stats.end()) {
    *source = Relative(it->second.path, ctx.x().base_dir);
    return std::to_string(it->second.episodes);
  }
  const std::string file = episodes::SplitPath(d.dir, split);
  if (!fs::is_regular_file(file)) {
    *source = "no stats, no split file";
    return "—";
  }
  auto ds = episodes::LoadDataset(file);
  *source =
      Relative(file, ctx.x().base_dir) + (ds.ok() ? " (counted)" : " (unreadable: " + ds.status().message() + ")");
  return ds.ok() ? std::to_string(ds->episodes.size()) : "—";
}

bool IsLawOracle(const std::string& name) { return name.rfind("law-", 0) == 0; }

struct Strays {
  int count = 0, scored = 0;
};
Strays CountStrays(const Results& r) {
  Strays s;
  for (const auto& o : r.episodes) {
    if (o.error) continue;
    ++s.scored;
    s.count += !o.m.success || o.m.ndtw < kStrayNdtw;
  }
  return s;
}

std::string Percent(int k, int n) { return n ? fmt::format("{:.1f}%", 100.0 * k / n) : "—"; }

// A bootstrap p of `resamples` (its floor is 2 / (B + 1)).
std::string PValue(double p, int resamples) {
  const double floor = 2.0 / (resamples + 1);
  return p <= floor ? fmt::format("≤ {:.4f}", floor) : fmt::format("{:.4f}", p);
}
std::string PValue(const eval::BootstrapInterval& b) { return PValue(b.p, b.resamples); }

std::string Share(double part, double whole) {
  return std::isfinite(part) && whole > 0 ? fmt::format("{:.0f}%", 100 * part / whole) : "—";
}

// Where each run's time went (train log sums, the eval time the experiment
// measured; start-up is the rest of the run's wall time), and the experiment's.
std::string TimeSplitTable(const Experiment& x) {
  std::string md =
      "### Where the time went\n\n"
      "Per run, from its train log (sums over the iterations of `collect_seconds`, `drain_seconds` (waiting for the "
      "actors to pause), `train_seconds`, `checkpoint_seconds`) and the experiment's timing of its `law eval` calls "
      "(`eval_wall_s`: checkpoint selection and the final evaluations); start-up is the rest of the run's wall time "
      "(processes starting, DDS discovery, the store and checkpoints opened, the final flush).\n\n"
      "| run | wall (training) | start-up | collection | waiting | training | checkpoints | evaluation | evaluation "
      "share |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  double wall = 0, startup = 0, collect = 0, wait = 0, train = 0, ckpt = 0, evals = 0;
  int timed = 0;
  for (const auto& r : x.runs) {
    const TimeSplit& t = r.time;
    if (!t.logged || !std::isfinite(r.wall_s)) {
      md += fmt::format("| {} | {} | no train log with times |\n", Cell(r.name), Duration(r.wall_s));
      continue;
    }
    const double up = std::max(0.0, r.wall_s - t.collect - t.wait - t.train - t.checkpoint);
    const double ev = std::isfinite(t.eval) ? t.eval : 0;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", Cell(r.name), Duration(r.wall_s),
                      Duration(up), Duration(t.collect), Duration(t.wait), Duration(t.train), Duration(t.checkpoint),
                      Duration(t.eval), Share(t.eval, r.wall_s + ev));
    ++timed;
    wall += r.wall_s;
    startup += up;
    collect += t.collect;
    wait += t.wait;
    train += t.train;
    ckpt += t.checkpoint;
    evals += ev;
  }
  if (timed == 0) return md + "\n";
  md += fmt::format("| **all runs** | {} | {} | {} | {} | {} | {} | {} | {} |\n", Duration(wall), Duration(startup),
                    Duration(collect), Duration(wait), Duration(train), Duration(ckpt), Duration(evals),
                    Share(evals, wall + evals));
  std::vector<std::string> pre;
  for (const auto& d : x.datasets)
    if (std::isfinite(d.pretrain_wall_s)) pre.push_back(fmt::format("{} {}", d.name, Duration(d.pretrain_wall_s)));
  md += fmt::format(
      "\nShares of all runs' time: start-up {}, collection {}, waiting {}, training {}, checkpoints {}, evaluation "
      "{}.",
      Share(startup, wall + evals), Share(collect, wall + evals), Share(wait, wall + evals), Share(train, wall + evals),
      Share(ckpt, wall + evals), Share(evals, wall + evals));
  if (std::isfinite(x.wall_s) && x.wall_s > 0)
    md += fmt::format(
        " Of the experiment's wall time ({}), evaluation took {}; the rest of it outside the runs ({}) is making the "
        "datasets, their statistics and oracle evaluations{}.",
        Duration(x.wall_s), Share(evals, x.wall_s), Duration(std::max(0.0, x.wall_s - wall - evals)),
        pre.empty() ? "" : fmt::format(", and pretraining the encoders ({})", fmt::join(pre, ", ")));
  return md + "\n\n";
}

}  // namespace

std::string RunsSection(const ReportContext& ctx) {
  const Experiment& x = ctx.x();
  std::string md = "## 1. What was run\n\n| | |\n|---|---|\n";
  auto row = [&](const char* k, const std::string& v) {
    if (!v.empty()) md += fmt::format("| {} | {} |\n", k, Cell(v));
  };
  row("experiment", x.name);
  row("preset", x.preset);
  row("commit", x.commit);
  row("started", x.started);
  row("host", x.host);
  double run_sum = 0;
  for (const auto& r : x.runs)
    if (std::isfinite(r.wall_s)) run_sum += r.wall_s;
  row("total wall time", Duration(x.wall_s));
  row("sum of run wall times", x.runs.empty() ? "" : Duration(run_sum));
  row("summary", "`" + x.summary_path + "`");
  md += "\n";
  if (x.commands.empty()) {
    md += "summary.json lists no commands.\n\n";
  } else {
    md += "Commands:\n\n```sh\n";
    for (const auto& c : x.commands) md += c + "\n";
    md += "```\n\n";
  }
  if (x.config_path.empty()) {
    md += "summary.json names no config file.\n\n";
  } else {
    md += fmt::format("Config `{}`:\n\n```yaml\n{}{}```\n\n", Relative(x.config_path, x.base_dir), x.config_text,
                      x.config_text.empty() || x.config_text.back() == '\n' ? "" : "\n");
  }
  md += "### Runs\n\n";
  if (x.runs.empty()) return md + "summary.json lists no runs.\n";
  md +=
      "Throughput is what the collection sustained: the mean over the metrics file's collect-phase lines from the "
      "first trajectory received (`RUN/metrics/learner.jsonl` or `RUN/metrics.jsonl`: `ingest_trajectories_per_s`, "
      "`ingest_steps_per_s`, the last `stored`), or, for a run without one (`law train`), the train log's collected "
      "episodes over its collection seconds.\n\n"
      "| run | dataset | supervision | seed | iterations logged | evals | final iteration | wall time | episodes/s | "
      "env steps/s | stored trajectories | from |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& r : x.runs) {
    int64_t final_it = INT64_MIN;
    for (const auto& e : r.evals) final_it = std::max(final_it, e.iteration);
    const Throughput& t = r.throughput;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", Cell(r.name), Cell(r.dataset),
                      Cell(r.supervision), r.seed, r.train_log.empty() ? "—" : std::to_string(r.train.size()),
                      r.evals.size(), final_it, Duration(r.wall_s),
                      std::isfinite(t.episodes_per_s) ? fmt::format("{:.2f}", t.episodes_per_s) : "—",
                      std::isfinite(t.steps_per_s) ? fmt::format("{:.1f}", t.steps_per_s) : "—",
                      t.stored >= 0 ? std::to_string(t.stored) : "—",
                      t.source.empty() ? "no metrics or train log" : Cell(Relative(t.source, r.run_dir)));
  }
  return md + "\n" + TimeSplitTable(x);
}

// Whether every episode's nDTW recomputes from what the pack keeps of its path
// (path_mm: the positions nDTW used, at 1 mm), against the dataset's dense
// reference; cached in the derived file ("ndtw_recompute") for the report
// written without the datasets.
Result<std::string> PathsParagraph(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  if (x.positions != "path_mm")
    return std::string(
        "**Paths:** this pack keeps agents' positions only for the example maps, rounded to 1 cm, or none: the "
        "episodes' nDTW cannot be recomputed from it (older packs; the pre-registered experiment's pack keeps every "
        "episode's path).\n\n");
  int64_t episodes = 0, over = 0, missing = 0;
  double worst = 0;
  for (const Dataset& d : x.datasets) {
    if (const nlohmann::json* c = ctx.Cached(d, "ndtw_recompute");
        c && c->is_object() && !ctx.Split(d, "val_seen").ok()) {
      episodes += c->value("episodes", int64_t{0});
      over += c->value("over_1e-3", int64_t{0});
      missing += c->value("no_reference", int64_t{0});
      worst = std::max(worst, c->value("max_abs_difference", 0.0));
      ctx.Derived(d)["ndtw_recompute"] = *c;
      continue;
    }
    int64_t n = 0, n_over = 0, n_missing = 0;
    double d_worst = 0;
    for (const Run& r : x.runs) {
      if (r.dataset != d.name) continue;
      std::vector<const Eval*> evals;
      for (const Eval& e : r.evals) evals.push_back(&e);
      for (const Eval& e : r.selection) evals.push_back(&e);
      for (const Eval* e : evals) {
        auto split = ctx.Split(d, e->split);
        if (!split.ok()) return split.status();
        LAW_ASSIGN_OR_RETURN(Results withp, LoadResults(e->results.path, /*with_positions=*/true));
        for (const Outcome& o : withp.episodes) {
          if (o.error) continue;
          const episodes::GroundTruth* gt = (*split)->Gt(o.episode_id);
          if (!gt || gt->locations.empty() || o.positions.empty()) {
            ++n_missing;
            continue;
          }
          const double ndtw =
              std::exp(-metrics::Dtw(o.positions, gt->locations) / (static_cast<double>(gt->locations.size()) * 3.0));
          const double diff = std::abs(ndtw - o.m.ndtw);
          d_worst = std::max(d_worst, diff);
          n_over += diff > 1e-3;
          ++n;
        }
      }
    }
    ctx.Derived(d)["ndtw_recompute"] = {
        {"episodes", n}, {"over_1e-3", n_over}, {"no_reference", n_missing}, {"max_abs_difference", d_worst}};
    episodes += n;
    over += n_over;
    missing += n_missing;
    worst = std::max(worst, d_worst);
  }
  return fmt::format(
      "**Paths:** every packed results file keeps each episode's path as its nDTW used it (`path_mm`: the positions "
      "with repeats left out, at 1 mm). Recomputed from them against the datasets' dense references: {} episodes, "
      "{} of them more than 0.001 from the nDTW the evaluation reported (largest difference {:.2g}){}.\n\n",
      episodes, over, worst, missing ? fmt::format("; {} without a reference or a path", missing) : "");
}

Result<std::string> DatasetsSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  std::string md = "## 2. Datasets\n\n";
  for (const auto& d : x.datasets) {
    md += fmt::format("### {}\n\n", d.name);
    if (!d.description.empty()) md += d.description + "\n\n";
    md += fmt::format("Directory `{}`{}.{}\n\n", Relative(d.dir, x.base_dir),
                      d.gen_command.empty() ? "" : ", made by `" + d.gen_command + "`", d.r2r_like ? " R2R-like." : "");
    md +=
        "| split | episodes | nDTW(shortest, reference) < 0.8 | mean geodesic (m) | from |\n"
        "|---|---:|---:|---:|---|\n";
    std::set<std::string> splits = {"train", "val_seen", "val_unseen"};
    for (const auto& [s, _] : d.stats) splits.insert(s);
    for (const auto& s : splits) {
      std::string source;
      const std::string size = SplitSize(ctx, d, s, &source);
      std::string below = "— (no stats)", geo = "—";
      if (auto it = d.stats.find(s); it != d.stats.end()) {
        const SplitStats& st = it->second;
        below = "— (stats made without --scenes)";
        if (st.ndtw_below_08 >= 0 && st.ndtw_counted > 0)
          below = fmt::format("{} ({} of {})",
                              Percent(static_cast<int>(st.ndtw_below_08), static_cast<int>(st.ndtw_counted)),
                              st.ndtw_below_08, st.ndtw_counted);
        if (std::isfinite(st.geodesic_mean)) geo = fmt::format("{:.2f}", st.geodesic_mean);
      }
      md += fmt::format("| {} | {} | {} | {} | {} |\n", s, size, below, geo, Cell(source));
    }
    md += "\n";
    if (d.oracles.empty()) {
      md += "No oracle results for this dataset in summary.json.\n\n";
      continue;
    }
    md += fmt::format(
        "Oracles as agents (`law eval-oracle`), {}. A LAW oracle *strays* on an episode it does not succeed on or "
        "follows with nDTW < {}.\n\n",
        std::isfinite(d.oracle_stop_radius)
            ? fmt::format("with the STOP radius ({:g} m) and look-ahead ({:g} m) the runs train with",
                          d.oracle_stop_radius, d.oracle_lookahead)
            : "at VLN-CE's 0.5 m STOP radius and LAW's 0.5 m look-ahead, whatever the runs trained with (the "
              "settings were not recorded then; see the config)",
        kStrayNdtw);
    md += MetricHeader({"oracle", "split", "episodes", "errors"}, {"strays"});
    for (const auto& o : d.oracles) {
      const MetricValues m = MeansOf(o.results);
      md += fmt::format("| {} | {} | {} | {} |", Cell(o.oracle), Cell(o.split), o.results.episodes.size(),
                        o.results.errors());
      for (int k = 0; k < kNumMetrics; ++k) md += fmt::format(" {} |", FormatValue(m[k], kMetrics[k]));
      if (IsLawOracle(o.oracle)) {
        const Strays s = CountStrays(o.results);
        md += fmt::format(" {} ({}) |\n", s.count, Percent(s.count, s.scored));
      } else {
        md += " — |\n";
      }
    }
    md += "\n";
  }
  LAW_ASSIGN_OR_RETURN(std::string paths, PathsParagraph(ctx));
  md += paths;
  std::vector<const Dataset*> r2r;
  for (const auto& d : x.datasets)
    if (d.r2r_like) r2r.push_back(&d);
  if (r2r.empty()) {
    md +=
        "No dataset of this experiment is R2R-like (`\"r2r_like\": true` in summary.json, or \"r2r\" in its name), "
        "so how often the LAW oracle strays on R2R-like routes is not measured here.\n";
  }
  for (const Dataset* d : r2r) {
    std::vector<std::string> parts;
    for (const auto& o : d->oracles)
      if (IsLawOracle(o.oracle)) {
        const Strays s = CountStrays(o.results);
        parts.push_back(fmt::format("{} on {}: {} of {} episodes ({})", o.oracle, o.split, s.count, s.scored,
                                    Percent(s.count, s.scored)));
      }
    if (parts.empty())
      md += fmt::format("{} is R2R-like but has no LAW oracle results, so its strays are not measured.\n", d->name);
    else
      md += fmt::format("On the R2R-like dataset {} the LAW oracle strays (fails, or nDTW < {}) on {}.\n", d->name,
                        kStrayNdtw, fmt::join(parts, "; "));
  }
  return md;
}

// How the episodes end, per dataset, split and supervision (each run's reported
// checkpoint; shares of its episodes, mean over seeds ± t interval).
std::string EndsTables(const Experiment& x) {
  const float near = metrics::MetricParams{}.success_distance;
  std::string md = fmt::format(
      "### How the episodes end\n\n"
      "Each episode once, by where it ended (shares of the episodes, mean over seeds ± 95% t interval): a "
      "success; else **passed the goal**: within {0:g} m of it (geodesic) at some step, as OS counts, but ended "
      "elsewhere; else **short, on the route**: ended within {0:g} m (Euclidean) of the dense reference path; else "
      "**off the route**. **No STOP**: of all the episodes, those that ran out of steps (in any row). **Route "
      "covered**: the share of the reference's length before the point of it nearest a failure's end (mean over "
      "the failures).\n\n",
      near);
  bool any = false;
  for (const auto& d : x.datasets) {
    std::string rows;
    for (const std::string& split : ReportSplits(x))
      for (const auto& sup : Supervisions(x, d.name)) {
        std::array<std::vector<double>, 6> v;
        for (const Run* r : RunsOf(x, d.name, sup)) {
          const Eval* e = FinalEval(*r, split);
          if (!e) continue;
          const Ends ends = EndsOf(e->results, near);
          if (ends.n == 0) continue;
          const double values[6] = {ends.success,   ends.passed,  ends.on_route,
                                    ends.off_route, ends.no_stop, ends.failure_progress};
          for (int k = 0; k < 6; ++k)
            if (std::isfinite(values[k])) v[k].push_back(values[k]);
        }
        if (v[0].empty()) continue;
        rows += fmt::format("| {} | {} | {} |", split, SupervisionLabel(sup), v[0].size());
        // Shares, formatted as SR is.
        for (const auto& values : v)
          rows += fmt::format(" {} |", FormatMean(eval::MeanWithInterval(values), Metric::kSr));
        rows += "\n";
      }
    if (rows.empty()) continue;
    any = true;
    md += fmt::format(
        "**{}**\n\n| split | supervision | seeds | SR | passed the goal | short, on the route | off the route | no "
        "STOP | route covered (failures) |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n{}\n",
        d.name, rows);
  }
  if (!any)
    md +=
        "Not measured: the results files have no `route_distance` (they were written before `law eval` "
        "recorded it).\n";
  return md;
}

std::string MainTableSection(const ReportContext& ctx) {
  const Experiment& x = ctx.x();
  std::string md =
      "## 3. Goal vs LAW pano (the paper's Table 1)\n\n"
      "Each run at its reported checkpoint (the one chosen on val_seen's first episodes, its `selection` in "
      "summary.json, never on val_unseen; without a selection, the highest iteration evaluated on the split); "
      "\"iteration\" is its range over the seeds. Mean over seeds ± the 95% "
      "Student t interval (n − 1 degrees of freedom; none with one seed). \"episodes\" is the number scored per seed "
      "(episodes with an error are left out); \"paper\" is Table 1 (SR SPL nDTW SDTW WA) with TL NE OS from the "
      "supplement's full table, on R2R.\n\n";
  for (const auto& d : x.datasets) {
    for (const std::string& split : ReportSplits(x)) {
      md += fmt::format("### {}, {}\n\n", d.name, split);
      md += MetricHeader({"supervision", "source", "seeds", "episodes", "iteration"});
      for (const char* sup : {kGoal, kLawPano}) {
        const auto runs = RunsOf(x, d.name, sup);
        const SeedSummary s = SummariseFinal(runs, split);
        if (runs.empty())
          md += fmt::format("| {} | ours | no runs |\n", SupervisionLabel(sup));
        else if (s.seeds.empty())
          md += fmt::format("| {} | ours | no eval of {} |\n", SupervisionLabel(sup), split);
        else
          md += fmt::format("| {} | ours | {} | {} | {} |{}\n", SupervisionLabel(sup), SeedsCell(s), Range(s.episodes),
                            Range(s.iterations), OurCells(s));
        md += fmt::format("| {} | paper | | | |{}\n", SupervisionLabel(sup), PaperCells(PaperRowOf(sup), split));
      }
      md += "\n";
    }
  }
  return md + EndsTables(x);
}

// Episode -> scene (its house) of a dataset's split: from the split when it is
// there, else from the derived file; empty when neither has it.
std::map<std::string, std::string> SceneOf(ReportContext& ctx, const Dataset& d, const std::string& split) {
  const std::string key = "scene_of/" + split;
  std::map<std::string, std::string> out;
  if (auto s = ctx.Split(d, split); s.ok()) {
    for (const auto& e : (*s)->data.episodes) out[e.episode_id] = e.scene_id;
  } else if (const nlohmann::json* c = ctx.Cached(d, key); c && c->is_object()) {
    for (const auto& [id, v] : c->items())
      if (v.is_string()) out[id] = v.get<std::string>();
  }
  if (!out.empty()) ctx.Derived(d)[key] = out;
  return out;
}

namespace {

std::string Bracket(const eval::BootstrapInterval& b) {
  return b.n == 0 || !std::isfinite(b.lo) ? "—" : fmt::format("[{}, {}]", FormatSigned(b.lo), FormatSigned(b.hi));
}

std::string TBracket(const eval::MeanInterval& m) {
  if (m.n < 2 || !std::isfinite(m.half_width)) return m.n == 1 ? "— (one seed)" : "—";
  return fmt::format("[{}, {}]", FormatSigned(m.mean - m.half_width), FormatSigned(m.mean + m.half_width));
}

}  // namespace

Result<std::string> PairedSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  const ReportOptions& o = ctx.options();
  const Dataset* primary_ds = ctx.AblationDataset();
  std::string md = fmt::format(
      "## 4. Paired comparison: LAW pano − goal\n\n"
      "Seed k of goal is paired with seed k of LAW pano (each run's reported checkpoint), episode by episode. "
      "**Intervals count every source of noise:** the 95% interval of the mean difference resamples seeds, the houses "
      "of the split, and the episodes within each house ({} resamples, seed {}; a cluster bootstrap over the seed × "
      "episode matrix, `eval::ClusteredBootstrapMean`), and its p is the two-sided bootstrap p for \"no difference\"; "
      "beside it the Student t interval over the seeds' mean differences, and the episode-only bootstrap (episodes "
      "averaged over seeds) that earlier reports used. **Primary** comparisons are {} on {} of {} (the paper's claim); "
      "every other row is secondary; each p is Holm-adjusted within its family, the primaries' or all secondary rows "
      "of this section (the column \"p (Holm)\"), and a reading of \"outside noise\" is an adjusted p below 0.05. "
      "The sign tests are exact binomial tests on the sign of each episode's seed-averaged difference "
      "(ties dropped): for success these are the discordant episodes.\n\n",
      o.resamples, o.seed, "SR, nDTW and WA", PrimarySplit(x), primary_ds ? primary_ds->name : "the benchmark dataset");
  struct Block {
    const Dataset* d;
    std::string split;
    Pairing p;
    size_t first_finding = 0, findings = 0;
    int houses = 0, left_out = 0;
  };
  std::vector<Block> blocks;
  std::vector<std::string> notes;  // per dataset without both supervisions
  for (const auto& d : x.datasets) {
    const auto goal = RunsOf(x, d.name, kGoal), pano = RunsOf(x, d.name, kLawPano);
    if (goal.empty() || pano.empty()) {
      blocks.push_back({&d, "", {}, 0, 0, 0, 0});
      continue;
    }
    for (const std::string& split : ReportSplits(x)) {
      LAW_ASSIGN_OR_RETURN(Pairing p, PairBySeed(goal, pano, split));
      Block b{&d, split, std::move(p), ctx.findings.size(), 0, 0, 0};
      if (!b.p.episodes.empty()) {
        const auto house_of = SceneOf(ctx, d, split);
        for (Metric m : kCompared) {
          Finding f{d.name, split, Compare(b.p, m, o.resamples, o.seed), {}, {}, false, NAN};
          const ClusteredDifference cd = CompareClustered(b.p, m, house_of, o.resamples, o.seed);
          f.clustered = cd.clustered;
          f.seeds = cd.seeds;
          b.houses = cd.houses;
          b.left_out = cd.left_out;
          f.primary = &d == primary_ds && b.split == PrimarySplit(x) &&
                      std::find(std::begin(kPrimary), std::end(kPrimary), m) != std::end(kPrimary);
          ctx.findings.push_back(f);
          ++b.findings;
        }
      }
      blocks.push_back(std::move(b));
    }
  }
  // Holm within each family: the primary comparisons, and the secondary ones.
  for (bool primary : {true, false}) {
    std::vector<size_t> family;
    std::vector<double> ps;
    for (size_t i = 0; i < ctx.findings.size(); ++i)
      if (ctx.findings[i].primary == primary) {
        family.push_back(i);
        ps.push_back(ctx.findings[i].Interval().p);
      }
    const std::vector<double> holm = eval::HolmAdjust(ps);
    for (size_t j = 0; j < family.size(); ++j) ctx.findings[family[j]].p_holm = holm[j];
  }

  for (const Block& b : blocks) {
    if (b.split.empty()) {
      const bool g = RunsOf(x, b.d->name, kGoal).empty(), p = RunsOf(x, b.d->name, kLawPano).empty();
      md += fmt::format("### {}\n\nNo comparison: {} has no {} runs.\n\n", b.d->name, b.d->name,
                        g && p ? "goal or LAW pano"
                        : g    ? "goal"
                               : "LAW pano");
      continue;
    }
    md += fmt::format("### {}, {}\n\n", b.d->name, b.split);
    if (b.p.episodes.empty()) {
      md += fmt::format("No episode of {} is evaluated for both (seeds in common with an eval of the split: {}).\n\n",
                        b.split, b.p.seeds.size());
      continue;
    }
    md += fmt::format(
        "Seeds paired: {}; {}{} in {} houses{}.\n\n", fmt::join(b.p.seeds, ", "), Episodes(b.p.episodes.size()),
        b.p.dropped ? fmt::format(" ({} episode runs with an error left out)", b.p.dropped) : "", b.houses,
        b.left_out ? fmt::format(" ({} not in every seed or of no known house: not in the cluster "
                                 "bootstrap)",
                                 b.left_out)
                   : "");
    md +=
        "| metric | goal | LAW pano | LAW pano − goal | 95% interval (seeds, houses, episodes) | p | p (Holm) | "
        "t interval over seeds | episode bootstrap | reading |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
    for (size_t i = b.first_finding; i < b.first_finding + b.findings; ++i) {
      const Finding& f = ctx.findings[i];
      const auto& iv = f.Interval();
      const bool outside = f.p_holm < 0.05;
      const Metric m = f.c.metric;
      md += fmt::format("| {}{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", Label(m),
                        f.primary ? " (primary)" : "", FormatValue(f.c.mean_a, m), FormatValue(f.c.mean_b, m),
                        FormatSigned(f.c.difference.mean), Bracket(iv), PValue(iv), PValue(f.p_holm, iv.resamples),
                        TBracket(f.seeds), Bracket(f.c.difference),
                        outside ? (iv.mean > 0 ? "LAW pano higher, outside noise" : "LAW pano lower, outside noise")
                                : "within noise (adjusted p ≥ 0.05)");
    }
    md +=
        "\n| sign test | LAW pano better | goal better | ties | p (exact) |\n"
        "|---|---:|---:|---:|---:|\n";
    for (Metric m : {Metric::kSr, Metric::kNdtw}) {
      const eval::SignTest t = SignTestOf(b.p, m);
      md += fmt::format("| {} | {} | {} | {} | {:.4g} |\n",
                        m == Metric::kSr ? "success (discordant episodes)" : "nDTW (ties dropped)", t.positive,
                        t.negative, t.ties, t.p);
    }
    md += "\n";
  }
  return md;
}

Result<std::string> AblationSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  std::string md = "## 6. Waypoint density (the paper's Table 2)\n\n";
  const Dataset* d = ctx.AblationDataset();
  if (!d) return md + "No dataset.\n";
  const auto sups = Supervisions(x, d->name);
  std::vector<std::string> extra;
  for (const auto& s : sups)
    if (s != kGoal && s != kLawPano) extra.push_back(s);
  md += fmt::format(
      "On {}, every supervision run there, each at its reported checkpoint; mean over seeds ± 95% t "
      "interval. ",
      d->name);
  if (extra.empty())
    md +=
        "There are no ablation runs (only goal and LAW pano), so this is the main table's rows in Table 2's "
        "layout. ";
  // Our spacing: the mean length L of the dense reference over the waypoints that supervise.
  auto val = ctx.Split(*d, "val_unseen");
  double length = 0, pano_gap = 0, step_gap = 0;
  int n = 0;
  const nlohmann::json* cached = ctx.Cached(*d, "spacing");
  const std::vector<episodes::Episode> none;
  for (const auto& ep : val.ok() ? (*val)->data.episodes : none) {
    const episodes::GroundTruth* gt = (*val)->Gt(ep.episode_id);
    if (!gt || gt->locations.size() < 2 || ep.reference_path.size() < 2) continue;
    double l = 0, r = 0;
    for (size_t i = 1; i < gt->locations.size(); ++i) l += (gt->locations[i] - gt->locations[i - 1]).norm();
    for (size_t i = 1; i < ep.reference_path.size(); ++i) r += (ep.reference_path[i] - ep.reference_path[i - 1]).norm();
    length += l;
    pano_gap += r / static_cast<double>(ep.reference_path.size() - 1);
    step_gap += l / static_cast<double>(gt->locations.size() - 1);
    ++n;
  }
  const bool measured = val.ok() || (cached && cached->is_object());
  if (!val.ok() && measured) {  // the dataset is not here: the sums the report made from it
    n = cached->value("episodes", 0);
    length = cached->value("length", 0.0);
    pano_gap = cached->value("pano_gap", 0.0);
    step_gap = cached->value("step_gap", 0.0);
  }
  if (measured)
    ctx.Derived(*d)["spacing"] = {{"episodes", n}, {"length", length}, {"pano_gap", pano_gap}, {"step_gap", step_gap}};
  auto spacing = [&](const std::string& s) -> std::string {
    if (n == 0) return "—";
    if (s == kGoal) return fmt::format("{:.2f}m", length / n);
    if (s == kLawPano) return fmt::format("{:.2f}m", pano_gap / n);
    if (s == "law-step") return fmt::format("{:.2f}m", step_gap / n);
    if (s.rfind("law-", 0) == 0) {
      const int k = std::atoi(s.c_str() + 4);
      if (k > 0) return fmt::format("{:.2f}m", length / n / (k + 1));
    }
    return "—";
  };
  if (measured)
    md += fmt::format(
        "Our distance between waypoints is measured on {} val_unseen ({} episodes with ground truth): goal the mean "
        "length L of the dense reference, LAW #N L / (N + 1), pano the mean gap between reference_path nodes, step "
        "the mean gap between gt locations. ",
        d->name, n);
  else
    md += fmt::format("Our distance between waypoints is not measured ({}). ", val.status().ToString());
  md += "The paper's numbers are its supplement's full table (Table 2 has no TL, NE, OS or WA).\n\n";
  for (const std::string& split : ReportSplits(x)) {
    md += fmt::format("### {}, {}\n\n", d->name, split);
    md += MetricHeader({"LAW", "source", "distance between waypoints", "seeds", "episodes"});
    for (const auto& s : sups) {
      const SeedSummary sum = SummariseFinal(RunsOf(x, d->name, s), split);
      const PaperRow* paper = PaperRowOf(s);
      const std::string label = paper ? std::string(paper->label) : SupervisionLabel(s);
      if (sum.seeds.empty())
        md += fmt::format("| {} | ours | {} | no eval of {} |\n", label, spacing(s), split);
      else
        md += fmt::format("| {} | ours | {} | {} | {} |{}\n", label, spacing(s), SeedsCell(sum), Range(sum.episodes),
                          OurCells(sum));
      md += fmt::format("| {} | paper | {} | | |{}\n", label, paper ? std::string(paper->spacing) : "—",
                        PaperCells(paper, split));
    }
    md += "\n";
  }
  std::vector<std::string> missing;
  for (const auto& r : kPaperRows)
    if (std::find(sups.begin(), sups.end(), std::string(r.supervision)) == sups.end())
      missing.push_back(std::string(r.label));
  if (!missing.empty()) md += fmt::format("Not run here (in the paper): {}.\n", fmt::join(missing, ", "));
  // The densest supervision against the paper's: LAW step's SR as a share of LAW
  // pano's (the paper has them on a par, 0.37 / 0.40 and 0.32 / 0.35), tested
  // against 80% by the contrast step - 0.8 pano with every source of noise resampled.
  const auto pano = RunsOf(x, d->name, kLawPano), step = RunsOf(x, d->name, "law-step");
  if (!pano.empty() && !step.empty()) {
    constexpr double kShare = 0.8;
    LAW_ASSIGN_OR_RETURN(Pairing p, PairBySeed(pano, step, kPrimarySplit, kShare));
    if (!p.episodes.empty()) {
      const ReportOptions& o = ctx.options();
      const ClusteredDifference cd =
          CompareClustered(p, Metric::kSr, SceneOf(ctx, *d, kPrimarySplit), o.resamples, o.seed);
      double sa = 0, sb = 0;
      for (const auto& e : p.episodes) {
        sa += e.a[static_cast<int>(Metric::kSr)];
        sb += e.b[static_cast<int>(Metric::kSr)];
      }
      const auto& iv = cd.clustered;
      md += fmt::format(
          "\n**LAW step against LAW pano** ({} {}, seeds {}, {} in {} houses): SR {} against {}, a ratio of {:.2f}. "
          "The contrast step − {:.1f} × pano is {} (95% interval over seeds, houses and episodes {}; t interval over "
          "seeds {}): {}.\n",
          d->name, kPrimarySplit, fmt::join(p.seeds, ", "), Episodes(p.episodes.size()), cd.houses,
          FormatValue(sb / p.episodes.size(), Metric::kSr), FormatValue(sa / p.episodes.size(), Metric::kSr),
          sa > 0 ? sb / sa : NAN, kShare, FormatSigned(iv.mean), Bracket(iv), TBracket(cd.seeds),
          iv.lo > 0   ? fmt::format("LAW step reaches {:.0f}% of LAW pano's SR, outside noise", 100 * kShare)
          : iv.hi < 0 ? fmt::format("LAW step is below {:.0f}% of LAW pano's SR, outside noise", 100 * kShare)
                      : fmt::format("these seeds cannot tell LAW step's SR from {:.0f}% of LAW pano's (the interval "
                                    "contains 0)",
                                    100 * kShare));
      // Ending without a STOP (running out of steps) is where LAW step's agents have
      // differed most from LAW pano's (docs/RECIPE.md); section 7 has it per checkpoint.
      auto no_stop = [&](const std::vector<const Run*>& runs) -> std::optional<double> {
        std::vector<double> v;
        for (const Run* r : runs)
          if (const Eval* e = FinalEval(*r, kPrimarySplit))
            if (const Ends ends = EndsOf(e->results, metrics::MetricParams{}.success_distance); ends.n)
              v.push_back(ends.no_stop);
        if (v.empty()) return std::nullopt;
        return eval::MeanWithInterval(v).mean;
      };
      const auto a = no_stop(step), b = no_stop(pano);
      auto text = [](const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : std::string("—"); };
      if (a || b)
        md += fmt::format(
            "Episodes that ran out of steps without a STOP there: LAW step {}, LAW pano {} (mean over seeds).\n",
            text(a), text(b));
    }
  }
  return md;
}

namespace {

Metric MetricOfKey(const std::string& key) {
  if (key == "success") return Metric::kSr;
  if (key == "ndtw") return Metric::kNdtw;
  if (key == "waypoint_accuracy") return Metric::kWa;
  if (key == "spl") return Metric::kSpl;
  return Metric::kSdtw;  // the registration's keys are checked on load
}

std::string SeedList(const std::vector<int>& seeds) {
  if (seeds.empty()) return "none";
  std::string out;
  for (size_t i = 0; i < seeds.size();) {
    size_t j = i;
    while (j + 1 < seeds.size() && seeds[j + 1] == seeds[j] + 1) ++j;
    out += (out.empty() ? "" : ", ") + (j > i ? fmt::format("{}-{}", seeds[i], seeds[j]) : std::to_string(seeds[i]));
    i = j + 1;
  }
  return out;
}

}  // namespace

Result<std::string> PreregisteredSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  if (!x.preregistration)
    return std::string(
        "**Not pre-registered.** This experiment's recipe and analysis were not fixed before its numbers were "
        "seen, and its val_unseen informed decisions (docs/RECIPE.md, \"Where val_unseen informed decisions\"): "
        "read it as history. The project's result is the pre-registered experiment, docs/RESULTS.md.\n");
  const Preregistration& p = *x.preregistration;
  std::string md = fmt::format(
      "## 0. The pre-registered result: {} − {} on the test split\n\n"
      "Registered {} (`{}`, the code at commit `{}`) before the test split existed. This section is checked against "
      "it; everything below it is secondary.\n\n",
      SupervisionLabel(p.b), SupervisionLabel(p.a), p.registered, "docs/PREREGISTRATION.md", p.commit);
  // What ran against what was registered.
  std::vector<std::string> checks;
  checks.push_back(x.preset == p.preset ? fmt::format("preset {} as registered", p.preset)
                                        : fmt::format("**preset {}, registered {}**", x.preset, p.preset));
  const auto settings = ConfigSettings(x.config_text);
  checks.push_back(settings == p.config_settings
                       ? fmt::format("the config's {} settings as registered", settings.size())
                       : "**the config differs from the registered one**");
  const Dataset* d = x.FindDataset(p.test.dataset);
  std::vector<std::string> missing, extra;
  for (const auto& [part, seeds] : p.seeds)
    for (int seed : seeds)
      for (const char* sup : part == "main"       ? std::vector<const char*>{"goal", "law-pano"}
                             : part == "ablation" ? std::vector<const char*>{"law-step", "law-2", "law-4"}
                                                  : std::vector<const char*>{"goal", "law-pano"}) {
        const std::string ds = part == "r2r-like" ? "r2r-like" : p.test.dataset;
        bool found = false;
        for (const Run* r : RunsOf(x, ds, sup))
          if (r->seed == seed && (ds != p.test.dataset || FinalEval(*r, "test"))) found = true;
        if (!found) missing.push_back(fmt::format("{}/{}/seed{}", ds, sup, seed));
      }
  for (const auto& r : x.runs)
    if (!p.Registers(r.dataset, r.supervision, r.seed)) extra.push_back(r.name);
  checks.push_back(missing.empty() ? "every registered run evaluated on the test split"
                                   : fmt::format("**missing: {}**", fmt::join(missing, ", ")));
  if (!extra.empty()) checks.push_back(fmt::format("**runs not registered: {}**", fmt::join(extra, ", ")));
  int other_code = 0;
  for (const Look& l : x.looks) other_code += !l.code_as_registered;
  checks.push_back(other_code == 0
                       ? "every look ran the registered commit's code"
                       : fmt::format("**{} look(s) ran other code than the registered commit's**", other_code));
  md += "**Against the registration:** " + fmt::format("{}", fmt::join(checks, "; ")) + ".\n\n";
  // Every look.
  md += fmt::format(
      "**The test split has had {} look{}** (each evaluation on it, noted before it ran; `test_looks.jsonl`):\n\n",
      x.looks.size(), x.looks.size() == 1 ? "" : "s");
  if (!x.looks.empty()) {
    md +=
        "| look | run | checkpoint | started (UTC) | why | commit | registered code "
        "|\n|---:|---|---:|---|---|---|---|\n";
    for (const Look& l : x.looks)
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", l.look, Cell(l.run), l.iteration, l.started,
                        Cell(l.why), Cell(l.commit), l.code_as_registered ? "yes" : "**no**");
    md += "\n";
  }
  if (!d) return md + fmt::format("No dataset '{}' in the experiment: nothing to compare.\n", p.test.dataset);
  // The primary comparison, as registered.
  LAW_ASSIGN_OR_RETURN(Pairing pairing, PairBySeed(RunsOf(x, d->name, p.a), RunsOf(x, d->name, p.b), "test"));
  if (pairing.episodes.empty()) return md + "No episode of the test split is evaluated for both: no result yet.\n";
  const auto house_of = SceneOf(ctx, *d, "test");
  std::vector<ClusteredDifference> diffs;
  std::vector<Comparison> comps;
  std::vector<double> ps;
  for (const auto& key : p.primary_metrics) {
    const Metric m = MetricOfKey(key);
    comps.push_back(Compare(pairing, m, p.resamples, p.bootstrap_seed));
    diffs.push_back(CompareClustered(pairing, m, house_of, p.resamples, p.bootstrap_seed));
    ps.push_back(diffs.back().clustered.p);
  }
  const std::vector<double> holm = eval::HolmAdjust(ps);
  md += fmt::format(
      "Seeds paired: {} ({} of them); {} in {} houses{}. The 95% interval resamples seeds, houses and episodes within "
      "a house ({} resamples, seed {}), p is its two-sided p for no difference, Holm-adjusted over the {} primary "
      "metrics; the verdict is the registered rule at α = {}.\n\n",
      SeedList(pairing.seeds), pairing.seeds.size(), Episodes(pairing.episodes.size()), diffs.front().houses,
      diffs.front().left_out ? fmt::format(" ({} left out: not in every seed)", diffs.front().left_out) : "",
      p.resamples, p.bootstrap_seed, p.primary_metrics.size(), p.alpha);
  md += fmt::format(
      "| metric | {} | {} | difference | 95% interval (seeds, houses, episodes) | p | p (Holm) | verdict | paper's "
      "gap (R2R val_unseen) |\n|---|---:|---:|---:|---:|---:|---:|---|---:|\n",
      SupervisionLabel(p.a), SupervisionLabel(p.b));
  int b_wins = 0, a_wins = 0;
  std::vector<std::string> verdicts;
  for (size_t i = 0; i < p.primary_metrics.size(); ++i) {
    const Metric m = MetricOfKey(p.primary_metrics[i]);
    const auto& iv = diffs[i].clustered;
    std::string verdict = "not told apart";
    if (holm[i] < p.alpha && iv.mean > 0) {
      verdict = SupervisionLabel(p.b) + " beats " + SupervisionLabel(p.a);
      ++b_wins;
    } else if (holm[i] < p.alpha && iv.mean < 0) {
      verdict = SupervisionLabel(p.a) + " beats " + SupervisionLabel(p.b);
      ++a_wins;
    }
    verdicts.push_back(fmt::format("{} {}", Label(m), verdict));
    const PaperRow *pa = PaperRowOf(p.a), *pb = PaperRowOf(p.b);
    const int k = static_cast<int>(m);
    const double paper = pa && pb ? pb->val_unseen[k] - pa->val_unseen[k] : NAN;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | **{}** | {} |\n", Label(m), FormatValue(comps[i].mean_a, m),
                      FormatValue(comps[i].mean_b, m), FormatSigned(iv.mean), Bracket(iv), PValue(iv),
                      PValue(holm[i], iv.resamples), verdict, FormatSigned(paper));
  }
  const bool beats = b_wins > 0 && a_wins == 0;
  md += fmt::format(
      "\n**Result, by the registered rule** ({0} beats {1} when it beats {1} on at least one primary metric and {1} "
      "beats it on none): **{0} {2} {1}** on the test split ({3}). The design detects an SR difference of {4:.3f} "
      "with 80% power at Holm's strictest step (the registration's power analysis).\n\n",
      SupervisionLabel(p.b), SupervisionLabel(p.a), beats ? "beats" : "does not beat", fmt::join(verdicts, "; "),
      p.power_sr_difference);
  // Every supervision on the test split (the ablation beside the main comparison).
  md += fmt::format(
      "**Every supervision on the test split** (each run's checkpoint chosen on {}; mean over seeds ± "
      "95% t interval):\n\n| supervision | seeds | episodes | SR | nDTW | WA | SPL |\n"
      "|---|---|---:|---:|---:|---:|---:|\n",
      p.selection.split);
  for (const auto& sup : Supervisions(x, d->name)) {
    const SeedSummary s = SummariseFinal(RunsOf(x, d->name, sup), "test");
    if (s.seeds.empty()) continue;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", SupervisionLabel(sup), SeedList(s.seeds),
                      Range(s.episodes), FormatMean(s.metrics[static_cast<int>(Metric::kSr)], Metric::kSr),
                      FormatMean(s.metrics[static_cast<int>(Metric::kNdtw)], Metric::kNdtw),
                      FormatMean(s.metrics[static_cast<int>(Metric::kWa)], Metric::kWa),
                      FormatMean(s.metrics[static_cast<int>(Metric::kSpl)], Metric::kSpl));
  }
  return md;
}

}  // namespace law::tools::experiment
