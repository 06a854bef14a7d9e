// The report's tables and words: what was run, the datasets, the main table,
// the paired comparison and the ablation (sections 1, 2, 3, 4, 6).
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <set>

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

std::string PValue(const eval::BootstrapInterval& b) {
  const double floor = 2.0 / (b.resamples + 1);
  return b.p <= floor ? fmt::format("≤ {:.4f}", floor) : fmt::format("{:.4f}", b.p);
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
  return md;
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
        "Oracles as agents (`law eval-oracle`). A LAW oracle *strays* on an episode it does not succeed on or "
        "follows with nDTW < {}.\n\n",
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

std::string MainTableSection(const ReportContext& ctx) {
  const Experiment& x = ctx.x();
  std::string md =
      "## 3. Goal vs LAW pano (the paper's Table 1)\n\n"
      "Each run at its final checkpoint (highest iteration evaluated on the split); mean over seeds ± the 95% "
      "Student t interval (n − 1 degrees of freedom; none with one seed). \"episodes\" is the number scored per seed "
      "(episodes with an error are left out); \"paper\" is Table 1 (SR SPL nDTW SDTW WA) with TL NE OS from the "
      "supplement's full table, on R2R.\n\n";
  for (const auto& d : x.datasets) {
    for (const char* split : kSplits) {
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
  return md;
}

Result<std::string> PairedSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  const ReportOptions& o = ctx.options();
  std::string md = fmt::format(
      "## 4. Paired comparison: LAW pano − goal\n\n"
      "Seed k of goal is paired with seed k of LAW pano (final checkpoints), episode by episode; each episode's "
      "difference is averaged over the seeds both have, and episodes with an error in either run are left out. The "
      "interval is the 95% percentile interval of the mean difference over {} paired bootstrap resamples of the "
      "episodes (seed {}), the p-value the bootstrap's two-sided one for \"no difference\". The sign tests are exact "
      "binomial tests on the sign of each episode's difference (ties dropped): for success these are the discordant "
      "episodes.\n\n",
      o.resamples, o.seed);
  for (const auto& d : x.datasets) {
    const auto goal = RunsOf(x, d.name, kGoal), pano = RunsOf(x, d.name, kLawPano);
    if (goal.empty() || pano.empty()) {
      md += fmt::format("### {}\n\nNo comparison: {} has no {} runs.\n\n", d.name, d.name,
                        goal.empty() && pano.empty() ? "goal or LAW pano"
                        : goal.empty()               ? "goal"
                                                     : "LAW pano");
      continue;
    }
    for (const char* split : kSplits) {
      md += fmt::format("### {}, {}\n\n", d.name, split);
      LAW_ASSIGN_OR_RETURN(Pairing p, PairBySeed(goal, pano, split));
      if (p.episodes.empty()) {
        md += fmt::format("No episode of {} is evaluated for both (seeds in common with an eval of the split: {}).\n\n",
                          split, p.seeds.size());
        continue;
      }
      md += fmt::format("Seeds paired: {}; {}{}.\n\n", fmt::join(p.seeds, ", "), Episodes(p.episodes.size()),
                        p.dropped ? fmt::format(" ({} episode runs with an error left out)", p.dropped) : "");
      md +=
          "| metric | goal | LAW pano | LAW pano − goal | 95% interval | p (bootstrap) | reading |\n"
          "|---|---:|---:|---:|---:|---:|---|\n";
      for (Metric m : kCompared) {
        const Comparison c = Compare(p, m, o.resamples, o.seed);
        const auto& b = c.difference;
        const bool outside = b.lo > 0 || b.hi < 0;
        md += fmt::format("| {} | {} | {} | {} | [{}, {}] | {} | {} |\n", Label(m), FormatValue(c.mean_a, m),
                          FormatValue(c.mean_b, m), FormatSigned(b.mean), FormatSigned(b.lo), FormatSigned(b.hi),
                          PValue(b),
                          outside ? (b.mean > 0 ? "LAW pano higher, outside noise" : "LAW pano lower, outside noise")
                                  : "within noise (interval contains 0)");
        ctx.findings.push_back({d.name, split, c});
      }
      md +=
          "\n| sign test | LAW pano better | goal better | ties | p (exact) |\n"
          "|---|---:|---:|---:|---:|\n";
      for (Metric m : {Metric::kSr, Metric::kNdtw}) {
        const eval::SignTest t = SignTestOf(p, m);
        md += fmt::format("| {} | {} | {} | {} | {:.4g} |\n",
                          m == Metric::kSr ? "success (discordant episodes)" : "nDTW (ties dropped)", t.positive,
                          t.negative, t.ties, t.p);
      }
      md += "\n";
    }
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
      "On {}, every supervision run there, each at its final checkpoint; mean over seeds ± 95% t "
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
  if (val.ok())
    md += fmt::format(
        "Our distance between waypoints is measured on {} val_unseen ({} episodes with ground truth): goal the mean "
        "length L of the dense reference, LAW #N L / (N + 1), pano the mean gap between reference_path nodes, step "
        "the mean gap between gt locations. ",
        d->name, n);
  else
    md += fmt::format("Our distance between waypoints is not measured ({}). ", val.status().ToString());
  md += "The paper's numbers are its supplement's full table (Table 2 has no TL, NE, OS or WA).\n\n";
  for (const char* split : kSplits) {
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
  return md;
}

}  // namespace law::tools::experiment
