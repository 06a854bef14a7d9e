// The report's pictures and their tables: metrics binned by nDTW(shortest,
// reference), training curves, and top-down maps of the episodes where goal and
// LAW pano differ most (sections 5, 7, 8).
#include <algorithm>
#include <set>

#include "common/image/plot.h"
#include "common/viz/topdown_map.h"
#include "tools/experiment_report.h"

namespace law::tools::experiment {
namespace {

using core::Result;
using core::Status;

constexpr image::Rgb kGoalColour = {220, 60, 40};
constexpr image::Rgb kPanoColour = {30, 150, 60};
constexpr image::Rgb kReferenceColour = {120, 160, 245};  // light, wide: visible under an agent that follows it
constexpr image::Rgb kPalette[] = {{220, 60, 40},  {30, 150, 60}, {40, 80, 230},  {150, 60, 190}, {230, 150, 20},
                                   {20, 160, 170}, {120, 90, 40}, {230, 90, 170}, {90, 90, 90}};
constexpr const char* kBinnedSplit = "val_unseen";
constexpr float kFollowThreshold = 0.5f;  // the WA threshold (metrics::MetricParams::waypoint_threshold)

image::Rgb ColourOf(const std::string& supervision, const std::vector<std::string>& all) {
  if (supervision == kGoal) return kGoalColour;
  if (supervision == kLawPano) return kPanoColour;
  size_t i = std::find(all.begin(), all.end(), supervision) - all.begin();
  return kPalette[2 + i % (std::size(kPalette) - 2)];
}

image::Rgb Lighter(image::Rgb c) {
  for (auto& v : c) v = static_cast<uint8_t>(v + (255 - v) * 6 / 10);
  return c;
}

std::string Interval(const eval::BootstrapInterval& b) {
  if (b.n == 0) return "—";
  return fmt::format("{:.3f} [{:.3f}, {:.3f}]", b.mean, b.lo, b.hi);
}

// The run with this seed, or null.
const Run* SeedRun(const std::vector<const Run*>& runs, int seed) {
  for (const Run* r : runs)
    if (r->seed == seed) return r;
  return nullptr;
}

// nDTW(shortest path, reference) of each episode of d's split: computed from
// the dataset when it is there, else read from the derived file; *failed: the
// episodes whose shortest path could not be followed.
Result<std::map<std::string, double>> ShortestNdtwOf(ReportContext& ctx, const Dataset& d, const std::string& split,
                                                     int* failed) {
  const std::string key = "shortest_ndtw/" + split;
  std::map<std::string, double> out;
  *failed = 0;
  auto s = ctx.Split(d, split);
  if (s.ok()) {
    LAW_ASSIGN_OR_RETURN(out, ShortestPathNdtws(**s, ctx.Worlds(d), ctx.options().threads, failed));
  } else if (const nlohmann::json* c = ctx.Cached(d, key); c && c->is_object()) {
    const nlohmann::json values = c->value("values", nlohmann::json::object());
    for (const auto& [id, v] : values.items())
      if (v.is_number()) out[id] = v.get<double>();
    *failed = c->value("failed", 0);
  } else {
    return s.status();
  }
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [id, v] : out) values[id] = v;
  ctx.Derived(d)[key] = {{"values", std::move(values)}, {"failed", *failed}};
  return out;
}

}  // namespace

Result<std::string> BinnedSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  const ReportOptions& o = ctx.options();
  std::vector<std::string> edges;
  for (double e : o.bin_edges) edges.push_back(fmt::format("{:.2f}", e));
  std::string md = fmt::format(
      "## 5. By nDTW(shortest path, reference)\n\n"
      "Episodes of {} binned by how far the described route is from the shortest one: nDTW of the shortest-path "
      "follower's path against the dense reference (datagen::ShortestPathNdtw, as `law dataset stats` computes it). "
      "Bins between {}, merged with a neighbour while they hold fewer than {} episodes. Each bar is the mean over "
      "the bin's episodes (each episode averaged over the paired seeds) with a 95% bootstrap interval over the "
      "bin's episodes ({} resamples).\n\n",
      kBinnedSplit, fmt::join(edges, ", "), o.min_bin_episodes, o.resamples);
  for (const auto& d : x.datasets) {
    const auto goal = RunsOf(x, d.name, kGoal), pano = RunsOf(x, d.name, kLawPano);
    md += fmt::format("### {}\n\n", d.name);
    if (goal.empty() || pano.empty()) {
      md += fmt::format("No figure: {} has no {} runs.\n\n", d.name,
                        goal.empty() && pano.empty() ? "goal or LAW pano"
                        : goal.empty()               ? "goal"
                                                     : "LAW pano");
      continue;
    }
    LAW_ASSIGN_OR_RETURN(Pairing p, PairBySeed(goal, pano, kBinnedSplit));
    if (p.episodes.empty()) {
      md += fmt::format("No figure: no {} episode is evaluated for both.\n\n", kBinnedSplit);
      continue;
    }
    int failed = 0;
    auto ndtw_or = ShortestNdtwOf(ctx, d, kBinnedSplit, &failed);
    if (!ndtw_or.ok()) {  // e.g. a dataset whose scenes are not here (Matterport3D)
      md += fmt::format("No figure: {}.\n\n", ndtw_or.status().ToString());
      continue;
    }
    const auto& ndtw = *ndtw_or;
    std::vector<double> values;
    std::vector<const PairedEpisode*> eps;
    for (const auto& e : p.episodes)
      if (auto it = ndtw.find(e.episode_id); it != ndtw.end()) {
        values.push_back(it->second);
        eps.push_back(&e);
      }
    const int unbinned = static_cast<int>(p.episodes.size() - eps.size());
    const auto bins = MakeBins(values, o.bin_edges, o.min_bin_episodes);
    BinFinding finding{d.name, kBinnedSplit, {}, {}, {}, {}};
    const Metric binned[] = {Metric::kSr, Metric::kNdtw, Metric::kWa};
    std::map<Metric, std::array<image::BarSeries, 2>> bars;
    for (Metric m : binned)
      bars[m] = {image::BarSeries{"goal", {}, kGoalColour}, image::BarSeries{"LAW pano", {}, kPanoColour}};
    std::vector<std::string> categories;
    std::string table =
        "| nDTW(shortest, reference) | episodes | goal SR | LAW pano SR | goal nDTW | LAW pano nDTW | goal WA | LAW "
        "pano WA |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Bin& b : bins) {
      categories.push_back(fmt::format("{}\nn={}", BinLabel(b), b.members.size()));
      table += fmt::format("| {} | {} |", BinLabel(b), b.members.size());
      finding.labels.push_back(BinLabel(b));
      finding.episodes.push_back(static_cast<int>(b.members.size()));
      for (Metric m : binned) {
        const int k = static_cast<int>(m);
        std::array<eval::BootstrapInterval, 2> iv;
        for (int side = 0; side < 2; ++side) {
          std::vector<double> v;
          for (size_t i : b.members) v.push_back(side == 0 ? eps[i]->a[k] : eps[i]->b[k]);
          iv[side] = eval::BootstrapMean(v, o.resamples, o.seed);
          auto& s = bars[m][side];
          s.values.push_back(iv[side].mean);
          s.lo.push_back(iv[side].lo);
          s.hi.push_back(iv[side].hi);
          table += " " + Interval(iv[side]) + " |";
        }
        if (m == Metric::kSr) finding.sr_diff.push_back(iv[1].mean - iv[0].mean);
        if (m == Metric::kNdtw) finding.ndtw_diff.push_back(iv[1].mean - iv[0].mean);
      }
      table += "\n";
    }
    ctx.bin_findings.push_back(finding);
    md += fmt::format("{}, paired{}{}.\n\n", Episodes(eps.size()),
                      unbinned ? fmt::format(", {} without nDTW(shortest, reference) left out", unbinned) : "",
                      failed ? fmt::format(" ({} whose shortest path could not be followed)", failed) : "");
    for (Metric m : {Metric::kSr, Metric::kNdtw}) {
      image::BarChart chart;
      chart.title = fmt::format("{} {}: {} by nDTW(shortest path, reference), 95% CI", d.name, kBinnedSplit, Label(m));
      chart.x_label = "nDTW(shortest path, reference); n = episodes in the bin";
      chart.categories = categories;
      chart.series = {bars[m][0], bars[m][1]};
      chart.y_max = 1;
      chart.width = 760;
      const std::string file = fmt::format("binned-{}-{}.png", SafeFileName(d.name), m == Metric::kSr ? "sr" : "ndtw");
      LAW_RETURN_IF_ERROR(image::PlotBars(ctx.ImagePath(file), chart));
      md += ctx.ImageLink(file, fmt::format("{} by nDTW bin", Label(m))) + "\n";
    }
    md += "\n" + table + "\n";
  }
  return md;
}

Result<std::string> CurvesSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  std::string md =
      "## 7. Training curves\n\n"
      "Per supervision the mean over seeds (thick) and each seed (thin): the training loss of each DAgger iteration "
      "(`train_log.jsonl`), and SR and nDTW of every checkpoint on the episodes that choose the run's checkpoint "
      "(the selection split's first episodes), or on val_unseen when the runs chose none. **No STOP**: the share "
      "of those episodes that ran out of steps without calling STOP.\n\n";
  for (const auto& d : x.datasets) {
    md += fmt::format("### {}\n\n", d.name);
    const auto sups = Supervisions(x, d.name);
    std::vector<image::Series> loss, sr, ndtw;
    // Every checkpoint's evals: the selection's when a run has them, else its val_unseen evals.
    std::string curve_split = "val_unseen";
    for (const Run& r : x.runs)
      if (r.dataset == d.name && !r.selection.empty()) {
        curve_split = fmt::format("{} (first {})", r.selection_split, r.selection_episodes);
        break;
      }
    auto curve_evals = [](const Run& r) {
      std::vector<const Eval*> evals;
      for (const auto& e : r.selection.empty() ? r.evals : r.selection)
        if (!r.selection.empty() || e.split == "val_unseen") evals.push_back(&e);
      std::sort(evals.begin(), evals.end(), [](auto* a, auto* b) { return a->iteration < b->iteration; });
      return evals;
    };
    std::string table = fmt::format(
        "| supervision | seeds | iterations logged | final loss | {} SR by checkpoint iteration (mean over "
        "seeds) | no STOP by checkpoint iteration | checkpoints chosen |\n|---|---:|---:|---:|---|---|---|\n",
        curve_split);
    for (const auto& s : sups) {
      const auto runs = RunsOf(x, d.name, s);
      const image::Rgb colour = ColourOf(s, sups);
      std::map<int64_t, std::vector<double>> loss_by_it, sr_by_it, ndtw_by_it, no_stop_by_it;
      auto thin = [&](std::vector<image::Series>& out, const std::string& name, std::vector<double> xs,
                      std::vector<double> ys) {
        if (ys.empty()) return;
        image::Series t{name, std::move(ys), Lighter(colour), std::move(xs)};
        t.thickness = 1.2f;
        t.markers = false;
        t.in_legend = false;
        out.push_back(std::move(t));
      };
      for (const Run* r : runs) {
        std::vector<double> lx, ly, ex, esr, endtw;
        for (const auto& t : r->train) {
          lx.push_back(static_cast<double>(t.iteration));
          ly.push_back(t.loss);
          loss_by_it[t.iteration].push_back(t.loss);
        }
        for (const Eval* e : curve_evals(*r)) {
          const MetricValues m = MeansOf(e->results);
          ex.push_back(static_cast<double>(e->iteration));
          esr.push_back(m[static_cast<int>(Metric::kSr)]);
          endtw.push_back(m[static_cast<int>(Metric::kNdtw)]);
          sr_by_it[e->iteration].push_back(esr.back());
          ndtw_by_it[e->iteration].push_back(endtw.back());
          if (const Ends ends = EndsOf(e->results, metrics::MetricParams{}.success_distance); ends.n)
            no_stop_by_it[e->iteration].push_back(ends.no_stop);
        }
        if (runs.size() > 1) {
          const std::string name = fmt::format("{} seed {}", s, r->seed);
          thin(loss, name, lx, ly);
          thin(sr, name, ex, esr);
          thin(ndtw, name, ex, endtw);
        }
      }
      auto mean_series = [&](std::vector<image::Series>& out, const std::map<int64_t, std::vector<double>>& by_it) {
        image::Series m{SupervisionLabel(s), {}, colour};
        for (const auto& [it, v] : by_it) {
          m.x.push_back(static_cast<double>(it));
          m.y.push_back(eval::MeanWithInterval(v).mean);
        }
        if (!m.y.empty()) out.push_back(std::move(m));
      };
      mean_series(loss, loss_by_it);
      mean_series(sr, sr_by_it);
      mean_series(ndtw, ndtw_by_it);
      auto by_it_text = [&](const std::map<int64_t, std::vector<double>>& by_it) {
        std::vector<std::string> text;
        for (const auto& [it, v] : by_it)
          text.push_back(
              fmt::format("{}: {:.3f}{}", it, eval::MeanWithInterval(v).mean,
                          v.size() == runs.size() ? "" : fmt::format(" ({} of {} seeds)", v.size(), runs.size())));
        return text.empty() ? std::string("no evals") : fmt::format("{}", fmt::join(text, ", "));
      };
      size_t logged = 0;
      bool any_log = false;
      std::vector<double> final_losses;
      std::vector<std::string> chosen;
      for (const Run* r : runs) {
        logged = std::max(logged, r->train.size());
        any_log |= !r->train_log.empty();
        if (!r->train.empty()) final_losses.push_back(r->train.back().loss);
        if (r->selected_iteration >= 0) chosen.push_back(fmt::format("seed {}: {}", r->seed, r->selected_iteration));
      }
      table +=
          fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", SupervisionLabel(s), runs.size(),
                      any_log ? std::to_string(logged) : "—",
                      final_losses.empty() ? "—" : fmt::format("{:.4f}", eval::MeanWithInterval(final_losses).mean),
                      by_it_text(sr_by_it), by_it_text(no_stop_by_it),
                      chosen.empty() ? "the last" : fmt::format("{}", fmt::join(chosen, ", ")));
    }
    const std::string base = "curves-" + SafeFileName(d.name);
    struct Plot {
      std::vector<image::Series>* series;
      std::string file, title, x_label, alt;
    } plots[] = {
        {&loss, base + "-loss.png", d.name + ": training loss per DAgger iteration", "DAgger iteration", "loss"},
        {&sr, base + "-checkpoints-sr.png", d.name + ": " + curve_split + " SR per checkpoint", "checkpoint iteration",
         "SR"},
        {&ndtw, base + "-checkpoints-ndtw.png", d.name + ": " + curve_split + " nDTW per checkpoint",
         "checkpoint iteration", "nDTW"},
    };
    for (const auto& p : plots) {
      if (p.series->empty()) {
        md += fmt::format("No {} values for {}.\n", p.alt, d.name);
        continue;
      }
      LAW_RETURN_IF_ERROR(image::PlotLines(ctx.ImagePath(p.file), p.title, p.x_label, *p.series, 760, 420));
      md += ctx.ImageLink(p.file, p.alt) + "\n";
    }
    md += "\n" + table + "\n";
  }
  return md;
}

namespace {

struct AgentPath {
  std::string label;
  image::Rgb colour;
  const Outcome* outcome;
  std::vector<bool> followed;
};

// Marks each agent's followed sub-instructions and writes the map.
Status DrawExample(const sim::World& world, const episodes::Episode& ep, const episodes::GroundTruth* gt,
                   std::vector<AgentPath>& agents, const std::string& path) {
  const auto& nav = world.navmesh();
  auto geodesic = [&](const geometry::Vec3& a, const geometry::Vec3& b) { return nav.GeodesicDistance(a, b); };
  for (auto& a : agents) a.followed = FollowedSubInstructions(ep, a.outcome->positions, geodesic, kFollowThreshold);
  viz::MapOptions mo;
  mo.side_panel_px = 480;
  mo.draw_navmesh = false;
  viz::TopDownMap map(world.scene(), &nav, mo);
  if (gt) map.DrawPath(gt->locations, kReferenceColour, 9);
  for (const auto& a : agents) map.DrawPath(a.outcome->positions, a.colour, 3);
  for (size_t i = 0; i < ep.reference_path.size(); ++i) {
    map.DrawMarker(ep.reference_path[i], {20, 40, 140}, 9);
    auto px = map.ToPixel(ep.reference_path[i]);
    map.DrawText({px.x - 4, px.y - 8}, std::to_string(i), 13, {255, 255, 255});
  }
  map.DrawMarker(ep.start_position, {250, 160, 20}, 6);
  const float panel_x = static_cast<float>(map.canvas().image().width - mo.side_panel_px + 10);
  float y = map.DrawPanelText(10, "episode " + ep.episode_id, 16, {0, 0, 0});
  y = map.DrawPanelText(y, "light blue: reference (gt locations); numbered: reference_path nodes; orange: start", 13,
                        {60, 60, 60});
  for (const auto& a : agents) {
    const auto& m = a.outcome->m;
    y = map.DrawPanelText(y,
                          fmt::format("{}: success {}, nDTW {:.2f}, WA {:.2f}, NE {:.2f} m", a.label, m.success ? 1 : 0,
                                      m.ndtw, m.wa, m.ne),
                          13, a.colour);
  }
  y += 8;
  if (ep.sub_instructions.empty()) {
    y = map.DrawPanelText(y, ep.instruction_text, 13, {0, 0, 0});
  } else {
    for (size_t i = 0; i < ep.sub_instructions.size(); ++i) {
      const auto& s = ep.sub_instructions[i];
      y = map.DrawPanelText(y, fmt::format("{}. ({}->{}) {}", i + 1, s.start_waypoint, s.end_waypoint, s.text), 13,
                            {0, 0, 0});
      float x = panel_x + 16;
      for (const auto& a : agents) {
        const std::string t = fmt::format("{} {}", a.label, a.followed[i] ? "followed" : "missed");
        map.canvas().Text({x, y}, t, 12, a.followed[i] ? a.colour : image::Rgb{150, 150, 150});
        x += map.canvas().TextWidth(t, 12) + 16;
      }
      y += 20;
    }
  }
  return map.Save(path);
}

}  // namespace

Result<std::string> ExamplesSection(ReportContext& ctx) {
  const Experiment& x = ctx.x();
  const ReportOptions& o = ctx.options();
  std::string md = fmt::format(
      "## 8. Examples: where goal and LAW pano differ most\n\n"
      "The {} val_unseen episodes per dataset with the largest |ΔWA| + |ΔnDTW| between the goal and the LAW pano "
      "agent of one seed (seed 1 when both have it). A sub-instruction counts as *followed* when the agent's path "
      "comes within {} m (the WA threshold; Euclidean and geodesic) of the sub-instruction's end waypoint at or "
      "after the point where it reached the end of the last followed sub-instruction: order matters, and a missed "
      "one does not move that point.\n\n",
      o.examples, kFollowThreshold);
  for (const auto& d : x.datasets) {
    md += fmt::format("### {}\n\n", d.name);
    const auto goal = RunsOf(x, d.name, kGoal), pano = RunsOf(x, d.name, kLawPano);
    std::set<int> common;
    for (const Run* g : goal)
      if (FinalEval(*g, "val_unseen"))
        for (const Run* p : pano)
          if (p->seed == g->seed && FinalEval(*p, "val_unseen")) common.insert(g->seed);
    if (common.empty() || o.examples <= 0) {
      md += o.examples <= 0 ? "No examples asked for (--examples 0).\n\n"
                            : "No examples: no seed has val_unseen evals of both goal and LAW pano.\n\n";
      continue;
    }
    const int seed = common.count(1) ? 1 : *common.begin();
    const Eval *eg = FinalEval(*SeedRun(goal, seed), "val_unseen"), *ep = FinalEval(*SeedRun(pano, seed), "val_unseen");
    LAW_ASSIGN_OR_RETURN(Results rg, LoadResults(eg->results.path, /*with_positions=*/true));
    LAW_ASSIGN_OR_RETURN(Results rp, LoadResults(ep->results.path, /*with_positions=*/true));
    auto split = ctx.Split(d, "val_unseen");
    const nlohmann::json* cached = ctx.Cached(d, "examples");
    if (!split.ok() && !cached) {
      md += fmt::format("No examples: {}.\n\n", split.status().ToString());
      continue;
    }
    struct Candidate {
      double score;
      std::string id;
      const Outcome *g, *p;
    };
    std::vector<Candidate> cands;
    for (const Outcome& g : rg.episodes) {
      const Outcome* p = rp.Find(g.episode_id);
      if (!p || g.error || p->error) continue;
      cands.push_back({std::fabs(g.m.wa - p->m.wa) + std::fabs(g.m.ndtw - p->m.ndtw), g.episode_id, &g, p});
    }
    std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
      return a.score != b.score ? a.score > b.score : a.id < b.id;
    });
    if (cands.size() > static_cast<size_t>(o.examples)) cands.resize(o.examples);
    md += fmt::format("Seed {}: goal `{}` (iteration {}), LAW pano `{}` (iteration {}).\n\n", seed, eg->results.path,
                      eg->iteration, ep->results.path, ep->iteration);
    nlohmann::json& derived = ctx.Derived(d)["examples"];
    if (!derived.is_object()) derived = nlohmann::json::object();
    for (const auto& c : cands) {
      std::vector<AgentPath> agents = {{"goal", kGoalColour, c.g, {}}, {"LAW pano", kPanoColour, c.p, {}}};
      const std::string file = fmt::format("example-{}-{}.png", SafeFileName(d.name), SafeFileName(c.id));
      // The episode's text and which sub-instructions each agent followed: from
      // the dataset (drawing the map), else from the derived file.
      nlohmann::json facts;
      const episodes::Episode* e = nullptr;
      if (split.ok())
        for (const auto& x : (*split)->data.episodes)
          if (x.episode_id == c.id) e = &x;
      if (e) {
        auto world = ctx.Worlds(d).Get(e->scene_id);
        if (!world.ok()) {
          md += fmt::format("#### Episode {}\n\nNo map: {}.\n\n", c.id, world.status().ToString());
          continue;
        }
        LAW_RETURN_IF_ERROR(DrawExample(**world, *e, (*split)->Gt(e->episode_id), agents, ctx.ImagePath(file)));
        facts = {{"instruction", e->instruction_text},
                 {"sub_instructions", nlohmann::json::array()},
                 {"followed", nlohmann::json::object()}};
        for (const auto& si : e->sub_instructions)
          facts["sub_instructions"].push_back({si.start_waypoint, si.end_waypoint, si.text});
        for (const auto& a : agents) facts["followed"][a.label] = a.followed;
      } else if (cached && cached->contains(c.id)) {
        facts = (*cached)[c.id];
        for (auto& a : agents) a.followed = facts["followed"].value(a.label, std::vector<bool>{});
      } else {
        md += fmt::format("#### Episode {}\n\nNo map: the episode is in neither the dataset nor the derived file.\n\n",
                          c.id);
        continue;
      }
      derived[c.id] = facts;
      md += fmt::format("#### Episode {} (|ΔWA| + |ΔnDTW| = {:.3f})\n\n{}\n\n", c.id, c.score,
                        ctx.ImageLink(file, "episode " + c.id));
      md += fmt::format("Instruction: \"{}\"\n\n", facts["instruction"].get<std::string>());
      md +=
          "| agent | success | nDTW | WA | NE (m) | TL (m) | sub-instructions followed "
          "|\n|---|---:|---:|---:|---:|---:|---:|\n";
      for (const auto& a : agents) {
        const int n = static_cast<int>(std::count(a.followed.begin(), a.followed.end(), true));
        md += fmt::format("| {} | {} | {:.3f} | {:.3f} | {} | {:.2f} | {} |\n", a.label, a.outcome->m.success ? 1 : 0,
                          a.outcome->m.ndtw, a.outcome->m.wa, FormatValue(a.outcome->m.ne, Metric::kNe),
                          a.outcome->m.tl, a.followed.empty() ? "—" : fmt::format("{} of {}", n, a.followed.size()));
      }
      const auto& subs = facts["sub_instructions"];
      if (subs.empty()) {
        md += "\nThe episode has no sub-instructions.\n\n";
        continue;
      }
      md += "\n| # | waypoints | sub-instruction | goal | LAW pano |\n|---:|---|---|---|---|\n";
      for (size_t i = 0; i < subs.size(); ++i) {
        auto said = [&](const AgentPath& a) { return i < a.followed.size() && a.followed[i] ? "followed" : "missed"; };
        md += fmt::format("| {} | {}→{} | {} | {} | {} |\n", i + 1, subs[i][0].get<int>(), subs[i][1].get<int>(),
                          Cell(subs[i][2].get<std::string>()), said(agents[0]), said(agents[1]));
      }
      md += "\n";
    }
  }
  return md;
}

}  // namespace law::tools::experiment
