// `law experiment-report`: an experiment's summary.json to a Markdown report
// with PNGs (tools/experiment_report.h).
#include <cstdio>
#include <sstream>

#include "common/core/fileio.h"
#include "common/episodes/episode.h"
#include "tools/commands.h"
#include "tools/experiment_analysis.h"
#include "tools/experiment_pack.h"
#include "tools/experiment_presets.h"
#include "tools/experiment_report.h"
#include "tools/experiment_summary.h"
#include "tools/preregistration.h"

namespace law::tools {
namespace {

struct ReportArgs {
  std::string summary;
  experiment::ReportOptions o;
};

core::Status RunExperimentReport(const ReportArgs& a) {
  for (size_t i = 1; i < a.o.bin_edges.size(); ++i)
    if (!(a.o.bin_edges[i] > a.o.bin_edges[i - 1]))
      return core::Status::InvalidArgument("--bin-edges must increase: {} after {}", a.o.bin_edges[i],
                                           a.o.bin_edges[i - 1]);
  LAW_ASSIGN_OR_RETURN(experiment::Experiment x, experiment::LoadExperiment(a.summary));
  LAW_RETURN_IF_ERROR(experiment::WriteReport(x, a.o));
  std::printf("wrote %s (%zu datasets, %zu runs; images in %s)\n", a.o.out.c_str(), x.datasets.size(), x.runs.size(),
              a.o.images_dir.c_str());
  return core::Status::Ok();
}

// ---- law preregistration check
struct PreregArgs {
  std::string file, preset, config;
  std::vector<std::string> runs;  // dataset/supervision/seed
};

core::Status RunPreregistrationCheck(const PreregArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto p, experiment::LoadPreregistration(a.file));
  experiment::CallOfExperiment call;
  call.preset = a.preset;
  LAW_ASSIGN_OR_RETURN(call.config_text, core::ReadFile(a.config));
  for (const auto& r : a.runs) {
    const size_t s1 = r.find('/'), s2 = r.rfind('/');
    if (s1 == std::string::npos || s2 == s1 || r.compare(s2 + 1, 4, "seed") != 0)
      return core::Status::InvalidArgument("--run '{}': expected DATASET/SUPERVISION/seedN", r);
    int seed = 0;
    try {
      seed = std::stoi(r.substr(s2 + 5));
    } catch (const std::exception&) {
      return core::Status::InvalidArgument("--run '{}': expected DATASET/SUPERVISION/seedN", r);
    }
    call.runs.push_back({r.substr(0, s1), r.substr(s1 + 1, s2 - s1 - 1), seed});
  }
  const auto diffs = experiment::DifferencesFrom(p, call);
  if (!diffs.empty()) {
    std::string all;
    for (const auto& d : diffs) all += "\n  " + d;
    return core::Status::InvalidArgument("{} does not register this call of the experiment:{}", a.file, all);
  }
  // For the experiment script: what the registration fixes.
  std::printf(
      "REG_COMMIT=%s\nTEST_DATASET=%s\nTEST_HOUSES=%d\nTEST_EPISODES=%d\nTEST_SEED=%llu\nSELECT_SPLIT=%s\n"
      "SELECT_EPISODES=%d\n",
      p.commit.c_str(), p.test.dataset.c_str(), p.test.houses, p.test.episodes_per_house,
      static_cast<unsigned long long>(p.test.seed), p.selection.split.c_str(), p.selection.episodes);
  return core::Status::Ok();
}

// ---- law experiment-power
struct PowerArgs {
  std::string summary, dataset = "benchmark", split = "val_unseen", a = "goal", b = "law-pano";
  experiment::PowerDesign design;
  int resamples = 10000;
  uint64_t seed = 1;
};

core::Status RunExperimentPower(const PowerArgs& a) {
  LAW_ASSIGN_OR_RETURN(experiment::Experiment x, experiment::LoadExperiment(a.summary));
  const experiment::Dataset* d = x.FindDataset(a.dataset);
  if (!d) return core::Status::InvalidArgument("{}: no dataset '{}'", a.summary, a.dataset);
  LAW_ASSIGN_OR_RETURN(auto pairing, experiment::PairBySeed(experiment::RunsOf(x, a.dataset, a.a),
                                                            experiment::RunsOf(x, a.dataset, a.b), a.split));
  if (pairing.seeds.size() < 2)
    return core::Status::InvalidArgument("{}: {} and {} share {} seed(s) on {} {}: a pilot needs 2 or more", a.summary,
                                         a.a, a.b, pairing.seeds.size(), a.dataset, a.split);
  const auto houses = experiment::HousesOf(x, *d, a.split);
  if (houses.empty())
    return core::Status::NotFound("{}: the houses of {} {} (neither the split nor the derived file has them)",
                                  a.summary, a.dataset, a.split);
  const auto& g = a.design;
  std::printf(
      "pilot: %s, %s %s, %s - %s, %zu seeds; design: %d seeds x %d houses x %g episodes; two-sided, "
      "alpha %g (and alpha / %d, Holm's first step), power %g\n",
      a.summary.c_str(), a.dataset.c_str(), a.split.c_str(), a.b.c_str(), a.a.c_str(), pairing.seeds.size(), g.seeds,
      g.houses, g.episodes_per_house, g.alpha, g.tests, g.power);
  std::printf("%-5s %8s %9s %9s %9s %9s | %9s %9s %9s | %9s %9s | %8s %9s\n", "", "pilot", "var seed", "var house",
              "var ep", "var resid", "SE pilot", "bootstrap", "simulated", "SE design", "bootstrap", "MDE", "MDE Holm");
  for (experiment::Metric m : {experiment::Metric::kSr, experiment::Metric::kNdtw, experiment::Metric::kWa}) {
    const auto e = experiment::EstimatePower(pairing, m, houses, g, a.resamples, a.seed);
    const auto& c = e.components;
    std::printf("%-5s %+8.3f %9.5f %9.5f %9.5f %9.5f | %9.4f %9.4f %9.4f | %9.4f %9.4f | %8.3f %9.3f\n",
                experiment::Label(m), e.pilot_difference, c.seed, c.cluster, c.episode, c.residual, e.se_pilot,
                e.se_pilot_bootstrap, e.se_pilot_simulated, e.se_design, e.se_design_bootstrap, e.mde, e.mde_holm);
  }
  std::printf(
      "SE: of the mean difference; pilot/design: from the variance components; bootstrap: the clustered "
      "bootstrap's (the analysis) on the pilot, simulated from the components at the pilot's and the design's "
      "size; MDE: the smallest true difference the analysis detects with the power given, at alpha and at "
      "alpha / tests\n");
  return core::Status::Ok();
}

// ---- law compare-results: two sets of agents on one split, paired by position
struct CompareArgs {
  std::vector<std::string> a, b;
  std::string dataset, split, a_label = "a", b_label = "b";
  int resamples = 10000;
  uint64_t seed = 1;
};

core::Status RunCompareResults(const CompareArgs& c) {
  if (c.a.size() != c.b.size() || c.a.empty())
    return core::Status::InvalidArgument("--a and --b pair results files by position: {} and {} given", c.a.size(),
                                         c.b.size());
  // Each pair as two runs of one seed (its position), each with that one eval.
  std::vector<experiment::Run> runs_a(c.a.size()), runs_b(c.b.size());
  for (size_t i = 0; i < c.a.size(); ++i)
    for (auto [runs, files] : {std::pair{&runs_a, &c.a}, std::pair{&runs_b, &c.b}}) {
      experiment::Run& r = (*runs)[i];
      r.seed = static_cast<int>(i + 1);
      experiment::Eval e;
      e.split = c.split;
      LAW_ASSIGN_OR_RETURN(e.results, experiment::LoadResults((*files)[i]));
      r.evals.push_back(std::move(e));
    }
  std::vector<const experiment::Run*> pa, pb;
  for (size_t i = 0; i < runs_a.size(); ++i) {
    pa.push_back(&runs_a[i]);
    pb.push_back(&runs_b[i]);
  }
  LAW_ASSIGN_OR_RETURN(auto pairing, experiment::PairBySeed(pa, pb, c.split));
  LAW_ASSIGN_OR_RETURN(auto split, episodes::LoadSplit(c.dataset, c.split));
  std::map<std::string, std::string> house_of;
  for (const auto& e : split.data.episodes) house_of[e.episode_id] = e.scene_id;
  const auto probe = experiment::CompareClustered(pairing, experiment::Metric::kSr, house_of, 100, c.seed);
  std::printf(
      "%s - %s on %s/%s: %zu pairs, %zu episodes in %d houses; 95%% interval over pairs, houses and episodes "
      "(%d resamples, seed %llu)\n",
      c.b_label.c_str(), c.a_label.c_str(), c.dataset.c_str(), c.split.c_str(), pairing.seeds.size(),
      pairing.episodes.size(), probe.houses, c.resamples, static_cast<unsigned long long>(c.seed));
  std::printf("%-5s %8s %8s %10s %22s %8s\n", "", c.a_label.c_str(), c.b_label.c_str(), "difference", "interval", "p");
  for (experiment::Metric m :
       {experiment::Metric::kSr, experiment::Metric::kSpl, experiment::Metric::kNdtw, experiment::Metric::kWa}) {
    const auto comp = experiment::Compare(pairing, m, 100, c.seed);
    const auto d = experiment::CompareClustered(pairing, m, house_of, c.resamples, c.seed).clustered;
    std::printf("%-5s %8.3f %8.3f %+10.3f      [%+.3f, %+.3f] %8.4f\n", experiment::Label(m), comp.mean_a, comp.mean_b,
                d.mean, d.lo, d.hi, d.p);
  }
  return core::Status::Ok();
}

}  // namespace

void RegisterExperimentCommands(CLI::App& app) {
  auto cr = std::make_shared<CompareArgs>();
  auto* crc = app.add_subcommand("compare-results",
                                 "two sets of agents' results on one split, the k-th of each paired: the difference "
                                 "and its cluster interval over the pairs, houses and episodes");
  crc->add_option("--a", cr->a, "results files (law eval --out) of the first set")->required()->expected(1, -1);
  crc->add_option("--b", cr->b, "as many of the second, in the same order")->required()->expected(1, -1);
  crc->add_option("--dataset", cr->dataset, "the dataset they were evaluated on (its houses)")->required();
  crc->add_option("--split", cr->split, "the split")->required();
  crc->add_option("--a-label", cr->a_label, "the first set's name")->capture_default_str();
  crc->add_option("--b-label", cr->b_label, "the second's")->capture_default_str();
  crc->add_option("--resamples", cr->resamples, "bootstrap resamples")
      ->check(CLI::Range(100, 1000000))
      ->capture_default_str();
  crc->callback([cr] { Finish(RunCompareResults(*cr)); });

  auto pr = std::make_shared<PreregArgs>();
  auto* prc = app.add_subcommand("preregistration", "check a call of the experiment against its pre-registration");
  prc->require_subcommand(1);
  auto* chk = prc->add_subcommand("check",
                                  "exit 0 and print what the file fixes (test split, selection, commit) when it "
                                  "registers the preset, config and runs; else name every difference");
  chk->add_option("--file", pr->file, "the pre-registration (docs/preregistration.json)")->required();
  chk->add_option("--preset", pr->preset, "the experiment script's --preset")->required();
  chk->add_option("--config", pr->config, "the config the runs train with (OUT/config.yaml)")->required();
  chk->add_option("--run", pr->runs, "a run to be evaluated on the test split: DATASET/SUPERVISION/seedN");
  chk->callback([pr] { Finish(RunPreregistrationCheck(*pr)); });

  auto pw = std::make_shared<PowerArgs>();
  auto* pc = app.add_subcommand("experiment-power",
                                "the smallest difference a planned design detects, from a pilot experiment's "
                                "variance components (seeds, houses, episodes)");
  pc->add_option("--summary", pw->summary, "the pilot's summary.json (a committed pack)")->required();
  pc->add_option("--dataset", pw->dataset, "dataset")->capture_default_str();
  pc->add_option("--split", pw->split, "the pilot's split")->capture_default_str();
  pc->add_option("--a", pw->a, "the baseline supervision")->capture_default_str();
  pc->add_option("--b", pw->b, "the supervision compared with it (b - a)")->capture_default_str();
  pc->add_option("--seeds", pw->design.seeds, "the design's seeds")->check(CLI::Range(1, 1000))->capture_default_str();
  pc->add_option("--houses", pw->design.houses, "its houses")->check(CLI::Range(1, 100000))->capture_default_str();
  pc->add_option("--episodes-per-house", pw->design.episodes_per_house, "its episodes per house")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  pc->add_option("--alpha", pw->design.alpha, "two-sided level")->check(CLI::Range(1e-6, 0.5))->capture_default_str();
  pc->add_option("--tests", pw->design.tests, "tests in the Holm family")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  pc->add_option("--power", pw->design.power, "power")->check(CLI::Range(0.5, 0.999))->capture_default_str();
  pc->add_option("--resamples", pw->resamples, "bootstrap resamples (the pilot's own interval)")
      ->check(CLI::Range(100, 1000000))
      ->capture_default_str();
  pc->callback([pw] { Finish(RunExperimentPower(*pw)); });

  auto a = std::make_shared<ReportArgs>();
  auto* ps = app.add_subcommand(
      "experiment-preset", "print a preset of the experiment (configs/experiment/presets.yaml) as bash assignments");
  auto pa = std::make_shared<std::pair<std::string, std::string>>("", "configs/experiment/presets.yaml");
  ps->add_option("name", pa->first, "the preset")->required();
  ps->add_option("--presets", pa->second, "the presets file");
  ps->callback([pa] {
    Finish([&]() -> core::Status {
      LAW_ASSIGN_OR_RETURN(auto p, experiment::LoadPreset(pa->second, pa->first));
      std::fputs(experiment::ShellAssignments(p).c_str(), stdout);
      return core::Status::Ok();
    }());
  });
  auto* sm =
      app.add_subcommand("experiment-summary", "write an experiment directory's summary.json from the files it holds");
  auto sa = std::make_shared<experiment::SummaryCall>();
  auto sruns = std::make_shared<std::vector<std::string>>();
  sm->add_option("--out", sa->out, "the experiment directory")->required();
  sm->add_option("--preset", sa->preset, "the preset")->required();
  sm->add_option("--commit", sa->commit, "the commits that made its files");
  sm->add_option("--started", sa->started, "when the experiment started");
  sm->add_option("--wall", sa->wall_s, "its wall time so far, seconds");
  sm->add_option("--command", sa->command, "this call's command line");
  sm->add_option("--gen", sa->gen, "law dataset gen's size flags");
  sm->add_option("--select", sa->select, "val_seen episodes that chose each run's checkpoint");
  sm->add_option("--run", *sruns, "a run: 'DATASET SUPERVISION SEED' (repeatable)");
  sm->callback([sa, sruns] {
    Finish([&]() -> core::Status {
      for (const auto& r : *sruns) {
        std::istringstream in(r);
        experiment::SummaryCall::RunId id;
        std::string rest;
        if (!(in >> id.dataset >> id.supervision >> id.seed) || (in >> rest))
          return core::Status::InvalidArgument("--run '{}': expected 'DATASET SUPERVISION SEED'", r);
        sa->runs.push_back(id);
      }
      return experiment::WriteSummary(*sa);
    }());
  });
  auto* pk = app.add_subcommand(
      "experiment-pack", "the compact copy of an experiment directory the repository keeps (tools/experiment_pack.h)");
  auto pka = std::make_shared<std::tuple<std::string, std::string, bool>>("", "", false);
  pk->add_option("out", std::get<0>(*pka), "the experiment directory (its summary.json)")->required();
  pk->add_option("pack", std::get<1>(*pka), "the pack directory")->required();
  pk->add_flag("--merge", std::get<2>(*pka), "keep the pack's runs of this preset and config that OUT does not hold");
  pk->callback([pka] { Finish(experiment::PackExperiment(std::get<0>(*pka), std::get<1>(*pka), std::get<2>(*pka))); });
  auto* c = app.add_subcommand("experiment-report",
                               "Markdown report and PNGs of an experiment from its summary.json (every number from "
                               "the files it names)");
  c->add_option("--summary", a->summary, "EXP/summary.json (schema in docs/ARCHITECTURE.md, 'Experiment report')")
      ->required();
  c->add_option("--out", a->o.out, "the report (Markdown)")->required();
  c->add_option("--images", a->o.images_dir, "directory for the PNGs")->required();
  c->add_option("--image-prefix", a->o.image_prefix, "how the report links images: PREFIX/FILE.png")
      ->capture_default_str();
  c->add_option("--resamples", a->o.resamples, "bootstrap resamples")
      ->check(CLI::Range(100, 1000000))
      ->capture_default_str();
  c->add_option("--seed", a->o.seed, "bootstrap seed")->capture_default_str();
  c->add_option("--examples", a->o.examples, "top-down example episodes per dataset")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  c->add_option("--min-bin-episodes", a->o.min_bin_episodes, "nDTW bins with fewer episodes are merged")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  c->add_option("--bin-edges", a->o.bin_edges, "nDTW(shortest, reference) bin edges, increasing")
      ->delimiter(',')
      ->expected(2, 100);
  c->add_option("--ablation-dataset", a->o.ablation_dataset,
                "dataset of the waypoint-density table (default: 'benchmark', else the first)");
  c->add_option("--threads", a->o.threads, "threads for nDTW(shortest, reference) (0 = all cores)");
  c->add_option("--write-derived", a->o.write_derived,
                "write what the report computed from the datasets' splits and scenes to this file (summary.json's "
                "\"derived\" file, read in their place when they are not there)");
  c->callback([a] { Finish(RunExperimentReport(*a)); });
}

}  // namespace law::tools
