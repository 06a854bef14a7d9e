// `law experiment-report`: the Markdown report of an experiment and its PNGs.
// The sections are functions of the experiment (and, for the figures and the
// comparisons, of the options); each returns its Markdown, starting with its
// "## N. Title" line. experiment_tables.cc writes the tables and words,
// experiment_figures.cc the pictures.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/episodes/episode.h"
#include "common/sim/world_cache.h"
#include "tools/experiment.h"
#include "tools/experiment_analysis.h"

namespace law::tools::experiment {

struct ReportOptions {
  std::string out;                              // the Markdown file
  std::string images_dir;                       // where the PNGs go
  std::string image_prefix = "images/results";  // how the Markdown links them: PREFIX/FILE.png
  int resamples = 10000;                        // bootstrap resamples
  uint64_t seed = 1;                            // bootstrap seed
  int examples = 4;                             // top-down example episodes per dataset
  int min_bin_episodes = 20;                    // nDTW bins with fewer episodes are merged
  std::vector<double> bin_edges = {0, 0.6, 0.7, 0.8, 0.9, 1.0};
  std::string ablation_dataset;  // default: the dataset named "benchmark", else the first
  int threads = 0;               // for nDTW(shortest, reference); 0 = all cores
  std::string write_derived;     // where to write what was computed from the datasets (empty: nowhere)
};

// The supervisions the comparisons are about.
inline constexpr const char* kGoal = "goal";
inline constexpr const char* kLawPano = "law-pano";
inline constexpr const char* kSplits[] = {"val_seen", "val_unseen"};
// The metrics of the paired comparison (the paper's Table 1).
inline constexpr Metric kCompared[] = {Metric::kSr, Metric::kSpl, Metric::kNdtw, Metric::kSdtw, Metric::kWa};
// The primary comparisons (the paper's claim): these metrics on val_unseen of
// the benchmark dataset (the ablation's); every other paired comparison is
// secondary and Holm-corrected as one family.
inline constexpr Metric kPrimary[] = {Metric::kSr, Metric::kNdtw, Metric::kWa};
inline constexpr const char* kPrimarySplit = "val_unseen";
// The splits the report's tables cover: val_seen, val_unseen, and the test split
// when any run has an eval of it.
std::vector<std::string> ReportSplits(const Experiment& x);
// Where the primary comparisons are: a pre-registered experiment's test split, else val_unseen.
std::string PrimarySplit(const Experiment& x);

// One paired comparison of LAW pano against goal, for the Reading paragraph:
// `c` over episodes averaged across seeds; `clustered` resamples seeds, houses
// and episodes (the reading uses it); `seeds` is the t interval over the seeds'
// mean differences.
struct Finding {
  std::string dataset, split;
  Comparison c;
  eval::BootstrapInterval clustered;
  eval::MeanInterval seeds;
  bool primary = false;
  double p_holm = NAN;  // the clustered p, Holm-adjusted within its family (the primaries, or the secondaries)
  // The interval the reading uses: the clustered one when there is one.
  const eval::BootstrapInterval& Interval() const { return clustered.n > 0 ? clustered : c.difference; }
};

// A bin's means for the Reading paragraph: per bin, LAW pano - goal.
struct BinFinding {
  std::string dataset, split;
  std::vector<std::string> labels;
  std::vector<int> episodes;
  std::vector<double> sr_diff, ndtw_diff;
};

// State shared by the sections: the experiment, the options, and each
// dataset's val_unseen split and scenes, loaded once.
class ReportContext {
 public:
  ReportContext(const Experiment& x, const ReportOptions& o) : x_(x), o_(o) {}
  // Reads the experiment's derived file, when it names one that exists.
  core::Status LoadDerived();
  const Experiment& x() const { return x_; }
  const ReportOptions& options() const { return o_; }
  // DATASET/split with its ground truth, loaded on first use.
  core::Result<const episodes::Split*> Split(const Dataset& d, const std::string& split);
  sim::WorldCache& Worlds(const Dataset& d);
  // The Markdown link of an image written as options().images_dir/FILE.
  std::string ImageLink(const std::string& file, const std::string& alt) const;
  std::string ImagePath(const std::string& file) const;
  // The dataset the ablation is on (or null when there is none).
  const Dataset* AblationDataset() const;
  // What the report computes from a dataset's splits and scenes (episode ->
  // scene, nDTW(shortest, reference), the examples' texts and which
  // sub-instructions an agent followed, the waypoint spacing) goes into
  // Derived(d)[key]; when the dataset is not there, Cached(d, key) is the same
  // value from the experiment's derived file (null: none).
  nlohmann::json& Derived(const Dataset& d) { return derived_out_[d.name]; }
  const nlohmann::json* Cached(const Dataset& d, const std::string& key) const;
  const nlohmann::json& derived() const { return derived_out_; }

  std::vector<Finding> findings;
  std::vector<BinFinding> bin_findings;

 private:
  const Experiment& x_;
  const ReportOptions& o_;
  std::map<std::string, std::unique_ptr<episodes::Split>> splits_;
  std::map<std::string, std::unique_ptr<sim::WorldCache>> worlds_;
  nlohmann::json derived_in_ = nlohmann::json::object(), derived_out_ = nlohmann::json::object();
};

// A pre-registered experiment's result on its test split, checked against the
// registration (before section 1); for an experiment without one, the line that
// says so.
core::Result<std::string> PreregisteredSection(ReportContext& ctx);
// Episode -> its house (scene id) on a dataset's split: the split's, or the derived file's.
std::map<std::string, std::string> SceneOf(ReportContext& ctx, const Dataset& d, const std::string& split);

std::string RunsSection(const ReportContext& ctx);              // 1
core::Result<std::string> DatasetsSection(ReportContext& ctx);  // 2
std::string MainTableSection(const ReportContext& ctx);         // 3
core::Result<std::string> PairedSection(ReportContext& ctx);    // 4
core::Result<std::string> BinnedSection(ReportContext& ctx);    // 5
core::Result<std::string> AblationSection(ReportContext& ctx);  // 6
core::Result<std::string> CurvesSection(ReportContext& ctx);    // 7
core::Result<std::string> ExamplesSection(ReportContext& ctx);  // 8
std::string ReadingSection(const ReportContext& ctx);           // 9

// Every section, then the file (written atomically).
core::Status WriteReport(const Experiment& x, const ReportOptions& options);

// Formatting shared by the sections.
std::string FormatValue(double v, Metric m);                    // TL, NE: 2 decimals; rates: 3
std::string FormatMean(const eval::MeanInterval& v, Metric m);  // "0.312 ± 0.041", or "0.312" for one seed
std::string FormatSigned(double v);                             // "+0.031"
std::string Cell(std::string text);                             // '|' escaped for a table cell
std::string SafeFileName(const std::string& s);                 // [A-Za-z0-9_-], others '_'
std::string SupervisionLabel(const std::string& s);             // "LAW pano", "goal", "LAW #4"
std::string Episodes(size_t n);                                 // "1 episode", "3 episodes"

}  // namespace law::tools::experiment
