// `law experiment-report`: an experiment's summary.json to a Markdown report
// with PNGs (tools/experiment_report.h).
#include <cstdio>

#include "tools/commands.h"
#include "tools/experiment_report.h"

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

}  // namespace

void RegisterExperimentCommands(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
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
