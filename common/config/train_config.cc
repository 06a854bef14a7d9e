#include "common/config/train_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include "common/core/fileio.h"

namespace law::config {
namespace {

using core::Status;

// One settable key: how to read it from a YAML node and write it back.
struct Key {
  std::function<void(const YAML::Node&)> set;
  std::function<void(YAML::Emitter&)> emit;
};

template <typename T>
Key Field(T* field) {
  return {[field](const YAML::Node& n) { *field = n.as<T>(); }, [field](YAML::Emitter& e) { e << *field; }};
}

// service.mode is parsed here once; everything after reads the enum.
Key ModeField(ServiceMode* field) {
  return {[field](const YAML::Node& n) {
            const std::string s = n.as<std::string>();
            if (s == "sync")
              *field = ServiceMode::kSync;
            else if (s == "async")
              *field = ServiceMode::kAsync;
            else
              throw YAML::Exception(n.Mark(), "'" + s + "' is not sync or async");
          },
          [field](YAML::Emitter& e) { e << Name(*field); }};
}

std::map<std::string, Key> PolicyKeys(policy::PolicyConfig* p) {
  std::map<std::string, Key> keys;
  policy::PolicyConfig::VisitFields(*p, [&](const char* key, auto& value) { keys[key] = Field(&value); });
  return keys;
}

std::map<std::string, std::map<std::string, Key>> Schema(TrainConfig* c) {
  return {
      {"", {{"seed", Field(&c->seed)}}},
      {"dataset", {{"dir", Field(&c->dataset_dir)}, {"split", Field(&c->split)}, {"scenes", Field(&c->scenes_dir)}}},
      {"policy", PolicyKeys(&c->policy)},
      {"dagger",
       {{"iterations", Field(&c->iterations)},
        {"update_size", Field(&c->update_size)},
        {"epochs", Field(&c->epochs)},
        {"tf_episodes", Field(&c->tf_episodes)},
        {"tf_epochs", Field(&c->tf_epochs)},
        {"batch_size", Field(&c->batch_size)},
        {"lr", Field(&c->lr)},
        {"lr_decay", Field(&c->lr_decay)},
        {"p", Field(&c->p)},
        {"supervision", Field(&c->supervision)},
        {"switch_iteration", Field(&c->switch_iteration)},
        {"inflection_coef", Field(&c->inflection_coef)},
        {"progress_alpha", Field(&c->progress_alpha)},
        {"stop_weight", Field(&c->stop_weight)},
        {"stop_radius", Field(&c->stop_radius)},
        {"law_lookahead", Field(&c->law_lookahead)},
        {"sample_actions", Field(&c->sample_actions)},
        {"grad_clip", Field(&c->grad_clip)},
        {"train_threads", Field(&c->train_threads)},
        {"train_kernels", Field(&c->train_kernels)},
        {"feature_cache_mb", Field(&c->feature_cache_mb)}}},
      {"collect", {{"envs", Field(&c->envs)}, {"threads", Field(&c->threads)}, {"max_steps", Field(&c->max_steps)}}},
      {"checkpoints", {{"keep", Field(&c->keep_checkpoints)}, {"retry_seconds", Field(&c->checkpoint_retry_seconds)}}},
      {"service",
       {{"mode", ModeField(&c->mode)},
        {"max_policy_lag", Field(&c->max_policy_lag)},
        {"max_record_bytes", Field(&c->max_record_bytes)},
        {"outbox_bytes", Field(&c->outbox_bytes)},
        {"resend_seconds", Field(&c->resend_seconds)},
        {"drain_seconds", Field(&c->drain_seconds)},
        {"flush_seconds", Field(&c->flush_seconds)},
        {"device", Field(&c->device)},
        {"store_direct_io", Field(&c->store_direct_io)}}},
  };
}

Status Set(std::map<std::string, std::map<std::string, Key>>& schema, const std::string& section,
           const std::string& key, const YAML::Node& value, const std::string& where) {
  auto s = schema.find(section);
  if (s == schema.end()) return Status::InvalidArgument("{}: unknown section '{}'", where, section);
  auto k = s->second.find(key);
  if (k == s->second.end())
    return Status::InvalidArgument("{}: unknown key '{}{}{}'", where, section, section.empty() ? "" : ".", key);
  try {
    k->second.set(value);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument("{}: key '{}{}{}': bad value '{}' ({})", where, section, section.empty() ? "" : ".",
                                   key, YAML::Dump(value), e.what());
  }
  return Status::Ok();
}

}  // namespace

const char* Name(ServiceMode m) { return m == ServiceMode::kAsync ? "async" : "sync"; }

core::Result<TrainConfig> TrainConfig::FromYaml(const std::string& yaml, const std::vector<std::string>& overrides) {
  TrainConfig c;
  auto schema = Schema(&c);
  // yaml-cpp reports bad syntax and non-scalar keys by throwing: every call into
  // it stays inside a try, so a bad file or --set is one error, not a crash.
  try {
    YAML::Node root = YAML::Load(yaml);
    if (root && !root.IsNull()) {
      if (!root.IsMap()) return Status::InvalidArgument("training config: top level must be a mapping");
      for (auto it = root.begin(); it != root.end(); ++it) {
        const std::string name = it->first.as<std::string>();
        if (it->second.IsMap()) {
          for (auto jt = it->second.begin(); jt != it->second.end(); ++jt)
            LAW_RETURN_IF_ERROR(Set(schema, name, jt->first.as<std::string>(), jt->second, "training config"));
        } else {
          LAW_RETURN_IF_ERROR(Set(schema, "", name, it->second, "training config"));
        }
      }
    }
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument("training config: not valid YAML: {}", e.what());
  }
  for (const auto& o : overrides) {
    auto eq = o.find('=');
    if (eq == std::string::npos) return Status::InvalidArgument("override '{}' is not key=value", o);
    std::string path = o.substr(0, eq), value = o.substr(eq + 1);
    auto dot = path.find('.');
    std::string section = dot == std::string::npos ? "" : path.substr(0, dot);
    std::string key = dot == std::string::npos ? path : path.substr(dot + 1);
    YAML::Node node;
    try {
      node = YAML::Load(value);
    } catch (const YAML::Exception& e) {
      return Status::InvalidArgument("override '{}': value '{}' is not valid YAML: {}", o, value, e.what());
    }
    LAW_RETURN_IF_ERROR(Set(schema, section, key, node, "override '" + o + "'"));
  }
  LAW_RETURN_IF_ERROR(c.policy.Validate());
  if (c.tf_episodes < 0 || c.tf_epochs < -1)
    return Status::InvalidArgument(
        "training config: need dagger.tf_episodes >= 0 (0: update_size) and tf_epochs >= -1 (-1: epochs), got {}, {}",
        c.tf_episodes, c.tf_epochs);
  if (c.train_kernels != "fused" && c.train_kernels != "eager")
    return Status::InvalidArgument("training config: dagger.train_kernels '{}' is not fused or eager", c.train_kernels);
  if (c.train_threads < 0 || c.train_threads > 1024)
    return Status::InvalidArgument("training config: dagger.train_threads {} is not 0 (every core) to 1024",
                                   c.train_threads);
  if (!(c.stop_weight > 0) || !std::isfinite(c.stop_weight))
    return Status::InvalidArgument("training config: dagger.stop_weight {} is not a weight > 0 (1: VLN-CE's loss)",
                                   c.stop_weight);
  // Below one forward step the follower could circle the goal without STOP; at or
  // above the 3 m of success, STOP labels would fall where an episode fails.
  if (!(c.stop_radius >= agent::kForwardStep && c.stop_radius < 3.0f))
    return Status::InvalidArgument(
        "training config: dagger.stop_radius {} m is not in [{}, 3) (0.5: VLN-CE's goal radius)", c.stop_radius,
        agent::kForwardStep);
  if (!(c.law_lookahead >= agent::kForwardStep && c.law_lookahead < 3.0f))
    return Status::InvalidArgument(
        "training config: dagger.law_lookahead {} m is not in [{}, 3) (0.5: LAW's candidate rule)", c.law_lookahead,
        agent::kForwardStep);
  if (!(c.lr_decay > 0 && c.lr_decay <= 1))
    return Status::InvalidArgument("training config: dagger.lr_decay {} is not in (0, 1]", c.lr_decay);
  if (!(c.feature_cache_mb >= 0) || !std::isfinite(c.feature_cache_mb))
    return Status::InvalidArgument("training config: dagger.feature_cache_mb {} is not a size >= 0 (0: off)",
                                   c.feature_cache_mb);
  if (!(c.grad_clip >= 0) || !std::isfinite(c.grad_clip) || !(c.checkpoint_retry_seconds > 0))
    return Status::InvalidArgument(
        "training config: need dagger.grad_clip >= 0 (0: off) and checkpoints.retry_seconds > 0 (got {}, {})",
        c.grad_clip, c.checkpoint_retry_seconds);
  if (c.iterations < 1 || c.update_size < 1 || c.epochs < 0 || c.batch_size < 1 || !(c.lr > 0 && c.lr <= 1) ||
      !(c.p > 0 && c.p <= 1) || c.envs < 1 || c.max_steps < 1 || c.keep_checkpoints < 1)
    return Status::InvalidArgument(
        "training config: need iterations, update_size, batch_size, envs, max_steps, checkpoints.keep >= 1, epochs >= "
        "0, "
        "0 < lr <= 1, 0 < p <= 1 (got iterations {}, update_size {}, epochs {}, batch_size {}, lr {}, p {}, envs {})",
        c.iterations, c.update_size, c.epochs, c.batch_size, c.lr, c.p, c.envs);
  // A simulator, renderer buffers and a policy state per env: a mistyped count
  // (an extra zero or three) is refused here, not by the OOM killer later.
  constexpr int kMaxEnvs = 4096;
  if (c.envs > kMaxEnvs)
    return Status::InvalidArgument("training config: collect.envs {} is more than {} simulators per process", c.envs,
                                   kMaxEnvs);
  if (!(c.resend_seconds > 0) || !(c.drain_seconds >= 0) || !(c.flush_seconds >= 0) || c.outbox_bytes < 1 ||
      c.max_record_bytes < 1)
    return Status::InvalidArgument(
        "training config: need service.resend_seconds > 0, drain_seconds >= 0, flush_seconds >= 0, outbox_bytes and "
        "max_record_bytes >= 1 (got {}, {}, {}, {}, {})",
        c.resend_seconds, c.drain_seconds, c.flush_seconds, c.outbox_bytes, c.max_record_bytes);
  return c;
}

core::Result<TrainConfig> TrainConfig::FromFile(const std::string& path, const std::vector<std::string>& overrides) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(path));
  auto c = FromYaml(text, overrides);
  if (!c.ok()) return c.status().WithContext(path);
  return c;
}

std::string TrainConfig::ToYaml() const {
  TrainConfig copy = *this;
  auto schema = Schema(&copy);
  YAML::Emitter e;
  e << YAML::BeginMap;
  for (auto& [section, keys] : schema) {
    if (section.empty()) {
      for (auto& [k, key] : keys) {
        e << YAML::Key << k << YAML::Value;
        key.emit(e);
      }
      continue;
    }
    e << YAML::Key << section << YAML::Value << YAML::BeginMap;
    for (auto& [k, key] : keys) {
      e << YAML::Key << k << YAML::Value;
      key.emit(e);
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace law::config
