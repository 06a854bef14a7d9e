// A pre-registered experiment (docs/PREREGISTRATION.md): what was fixed, and
// committed, before its test split was first evaluated, read from its JSON file
// (docs/preregistration.json). scripts/experiment-law-vs-goal.sh refuses to
// evaluate on the test split what the file does not register, and `law
// experiment-report` checks the pack against it and reads its analysis from it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::tools::experiment {

struct Preregistration {
  std::string path;
  std::string experiment;  // "law-vs-goal"
  std::string registered;  // the date it was written (YYYY-MM-DD)
  std::string commit;      // the code the experiment runs (a later commit's runs are another look)
  std::string preset;      // the experiment script's --preset
  std::string config;      // the config file, as the script copies it into OUT
  // The config's settings (its lines without comments and blank lines): the
  // runs' OUT/config.yaml must hold exactly these.
  std::vector<std::string> config_settings;
  // Per part (main, ablation, r2r-like), the seeds it runs.
  std::map<std::string, std::vector<int>> seeds;
  struct TestSplit {
    std::string dataset = "benchmark";
    int houses = 0, episodes_per_house = 0;
    uint64_t seed = 0;  // law dataset gen --test-seed
  } test;
  struct Selection {
    std::string split = "val_seen";
    int episodes = 0;  // the first N of the split
  } selection;
  // The comparison b - a on the primary metrics (eval results' summary keys:
  // success, ndtw, waypoint_accuracy), two-sided, Holm over them at `alpha`.
  std::string a = "goal", b = "law-pano";
  std::vector<std::string> primary_metrics;
  double alpha = 0.05;
  int resamples = 10000;
  uint64_t bootstrap_seed = 1;
  double power_sr_difference = 0;  // the smallest SR difference the design detects at 80% (the file's power section)

  // The part a supervision's runs belong to: goal and law-pano on the benchmark
  // dataset are "main", law-step and law-N "ablation", r2r-like's "r2r-like".
  static std::string PartOf(const std::string& dataset, const std::string& supervision);
  bool Registers(const std::string& dataset, const std::string& supervision, int seed) const;
};

// Reads and validates the file: every field present and of its type, the
// seeds positive and unique per part, at least one primary metric, alpha in
// (0, 1). An error names the file and the field.
core::Result<Preregistration> LoadPreregistration(const std::string& path);

// A config's settings: its lines without comments (#...) and blank lines.
std::vector<std::string> ConfigSettings(const std::string& text);

// What differs between a call of the experiment and its pre-registration, one
// line each (empty: nothing): the preset, the config's settings, and runs the
// file does not register ("dataset/supervision/seedN").
struct CallOfExperiment {
  std::string preset;
  std::string config_text;
  struct RunKey {
    std::string dataset, supervision;
    int seed = 0;
  };
  std::vector<RunKey> runs;
};
std::vector<std::string> DifferencesFrom(const Preregistration& p, const CallOfExperiment& call);

}  // namespace law::tools::experiment
