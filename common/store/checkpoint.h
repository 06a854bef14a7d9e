// Checkpoints: the manifest (iteration, beta, counters, seed, configs), model and
// optimizer bytes, each CRC-checked, in one file written atomically (temporary
// file, fsync, rename); the last K are kept. Loading verifies everything and
// falls back to the previous checkpoint when the newest is damaged.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::store {

struct Checkpoint {
  uint64_t iteration = 0;  // DAgger iterations completed
  double beta = 1;
  uint64_t dataset_episodes = 0;
  uint64_t store_bytes = 0;
  uint64_t policy_version = 0;
  std::string policy_config_json;
  std::string train_config_yaml;
  uint64_t seed = 0;
  uint64_t run_id = 0;
  uint64_t collected_steps = 0;
  uint64_t train_updates = 0;
  std::vector<double> iteration_loss;
  uint64_t trained_records = 0;           // the last iteration trained on records [0, trained_records)
  std::vector<uint64_t> version_records;  // store size when version k+1 was published
  std::string model;                      // Policy::ExportWeights
  std::string optimizer;                  // Policy::ExportOptimizer
};

std::string EncodeCheckpoint(const Checkpoint& c);
core::Result<Checkpoint> DecodeCheckpoint(const std::string& bytes, const std::string& origin);

// DIR/ckpt-NNNNNN.law for iteration N.
std::string CheckpointPath(const std::string& dir, uint64_t iteration);
// Writes atomically and deletes all but the newest `keep`.
core::Status SaveCheckpoint(const std::string& dir, const Checkpoint& c, int keep);
// Newest checkpoint in DIR that verifies; NotFound if there is none. `skipped`
// lists damaged files passed over.
core::Result<Checkpoint> LoadLatestCheckpoint(const std::string& dir, std::vector<std::string>* skipped = nullptr);
core::Result<Checkpoint> LoadCheckpoint(const std::string& path);

}  // namespace law::store
