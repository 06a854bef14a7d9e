// The experiment's presets (configs/experiment/presets.yaml): per preset the
// training config, the dataset sizes, the encoders' pretraining, the val_seen
// episodes that choose each run's checkpoint, and the call's defaults (seeds,
// parts, pack). The one place presets are defined: the experiment script reads
// a preset through `law experiment-preset NAME` (ShellAssignments).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::tools::experiment {

struct DatasetSizes {
  int houses = 0, val_unseen_houses = 0, episodes_per_house = 0, val_episodes_per_house = 0;
  std::optional<int> two_floor_every;  // unset: law dataset gen's own default
};

struct Pretraining {
  int frames = 0, epochs = 0;
};

struct Preset {
  std::string name;
  std::string config;  // the training config's path
  DatasetSizes dataset;
  std::optional<Pretraining> pretrain;  // unset: random encoders, trained end to end
  int select = 0;                       // val_seen episodes that choose a run's checkpoint
  std::string seeds;                    // the default --seeds: N or A-B
  std::vector<std::string> parts;       // the default --parts: main, ablation, r2r-like
  std::string pack;                     // the default --pack ("" none)

  // `law dataset gen`'s size flags, in the order the experiment has always used.
  std::vector<std::string> GenFlags() const;
  std::vector<std::string> PretrainFlags() const;
};

// Every preset of `path`. Errors name the file, the preset, the field and the
// value: an unknown field, a missing one, a number that is not positive, an
// unknown part, seeds that are not N or A-B.
core::Result<std::map<std::string, Preset>> LoadPresets(const std::string& path);
// The preset `name` of `path`; an unknown name lists the presets there.
core::Result<Preset> LoadPreset(const std::string& path, const std::string& name);
// Bash assignments of the preset (CONFIG, GEN and PRETRAIN arrays, SELECT,
// PRESET_SEEDS, PRESET_PARTS comma-separated, PRESET_PACK), each value quoted.
std::string ShellAssignments(const Preset& p);

}  // namespace law::tools::experiment
