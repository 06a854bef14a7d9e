#include "learner/status.h"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace law::learner {

void MinMeanMax::Add(double v) {
  min = std::min(min, v);
  max = std::max(max, v);
  sum += v;
  ++n;
}

void IngestInterval::Add(uint32_t actor, uint64_t record_steps, uint64_t record_bytes, double record_lag) {
  ++trajectories;
  steps += record_steps;
  bytes += record_bytes;
  lag.Add(record_lag);
  auto& a = actors[actor];
  ++a.trajectories;
  a.steps += record_steps;
  a.lag_sum += record_lag;
}

uint64_t LearnerNumbers::refused_total() const {
  uint64_t n = 0;
  for (uint64_t c : refused) n += c;
  return n;
}

void LearnerNumbers::SetIngest(const IngestInterval& iv, double seconds) {
  const double dt = std::max(1e-3, seconds);
  ingest_trajectories_per_s = static_cast<double>(iv.trajectories) / dt;
  ingest_steps_per_s = static_cast<double>(iv.steps) / dt;
  ingest_mb_per_s = static_cast<double>(iv.bytes) / dt / 1e6;
  ingest_records_per_append = iv.appends ? static_cast<double>(iv.trajectories) / static_cast<double>(iv.appends) : 0.0;
  lag_min = iv.lag.Min();
  lag_mean = iv.lag.Mean();
  lag_max = iv.lag.Max();
  for (auto& a : actors) {
    auto it = iv.actors.find(a.id);
    if (it == iv.actors.end()) continue;
    a.trajectories_per_s = static_cast<double>(it->second.trajectories) / dt;
    a.lag_mean = it->second.trajectories ? it->second.lag_sum / static_cast<double>(it->second.trajectories) : 0.0;
  }
}

nlohmann::json ToJson(const LearnerNumbers& n) {
  nlohmann::json refused = nlohmann::json::object();
  for (size_t k = 0; k < store::kNumRefusals; ++k) refused[store::Name(static_cast<store::Refusal>(k))] = n.refused[k];
  nlohmann::json actors = nlohmann::json::object();
  for (const auto& a : n.actors)
    actors[std::to_string(a.id)] = {
        {"steps_per_s", a.steps_per_s}, {"trajectories_per_s", a.trajectories_per_s}, {"lag_mean", a.lag_mean},
        {"outbox", a.outbox},           {"policy_version", a.policy_version},         {"eval", a.eval},
        {"refused", a.refused}};
  return {{"process", "learner"},
          {"iteration", n.iteration},
          {"iterations", n.iterations},
          {"beta", n.beta},
          {"phase", wire::Name(n.phase)},
          {"policy_version", n.policy_version},
          {"ingest_trajectories_per_s", n.ingest_trajectories_per_s},
          {"ingest_steps_per_s", n.ingest_steps_per_s},
          {"ingest_records_per_append", n.ingest_records_per_append},
          {"ingest_mb_per_s", n.ingest_mb_per_s},
          {"lag_min", n.lag_min},
          {"lag_mean", n.lag_mean},
          {"lag_max", n.lag_max},
          {"stored", n.stored},
          {"store_bytes", n.store_bytes},
          {"collected", n.collected},
          {"update_size", n.update_size},
          {"refused", n.refused_total()},
          {"refused_by_kind", refused},
          {"duplicates", n.duplicates},
          {"store_error", n.store_error},
          {"store_refused_batches", n.store_refused_batches},
          {"train_samples_per_s", n.train_samples_per_s},
          {"loss", n.loss},
          {"skipped_updates", n.skipped_updates},
          {"skipped_records", n.skipped_records},
          {"rss_mb", n.rss_mb},
          {"actors", actors}};
}

std::string EvalLine(const law_wire_EvalResult& r, double t) {
  return nlohmann::json{{"t", t},
                        {"policy_version", r.policy_version},
                        {"iteration", r.iteration},
                        {"split", r.split ? r.split : ""},
                        {"episodes", r.episodes},
                        {"tl", r.tl},
                        {"ne", r.ne},
                        {"os", r.os},
                        {"sr", r.sr},
                        {"spl", r.spl},
                        {"ndtw", r.ndtw},
                        {"sdtw", r.sdtw},
                        {"wa", r.wa}}
      .dump();
}

law_wire_LearnerStatus ToSample(const LearnerNumbers& n, uint64_t run_id, uint64_t incarnation) {
  law_wire_LearnerStatus s{};
  s.wire_version = wire::kWireVersion;
  s.incarnation = incarnation;
  s.run_id = run_id;
  s.iteration = n.iteration;
  s.iterations = n.iterations;
  s.beta = n.beta;
  s.phase = wire::ToWire(n.phase);
  s.policy_version = n.policy_version;
  s.stored = n.stored;
  s.store_bytes = n.store_bytes;
  s.collected = n.collected;
  s.update_size = static_cast<uint32_t>(n.update_size);
  s.ingest_trajectories_per_s = n.ingest_trajectories_per_s;
  s.ingest_steps_per_s = n.ingest_steps_per_s;
  s.ingest_mb_per_s = n.ingest_mb_per_s;
  s.train_samples_per_s = n.train_samples_per_s;
  s.loss = n.loss;
  s.refused = n.refused_total();
  s.duplicates = n.duplicates;
  s.lag_min = n.lag_min;
  s.lag_mean = n.lag_mean;
  s.lag_max = n.lag_max;
  s.rss_mb = n.rss_mb;
  return s;
}

}  // namespace law::learner
