// Evaluation of a trained policy: a pool of policies (one per worker thread)
// and an agent factory for eval::RunSplit that renders the simulator's view at
// the policy's sizes and acts greedily.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/eval/evaluator.h"
#include "common/policy/policy.h"

namespace law::actor {

class PolicyPool : public std::enable_shared_from_this<PolicyPool> {
 public:
  // `workers` policies of `config`, each loaded with `weights`.
  static core::Result<std::shared_ptr<PolicyPool>> Create(policy::PolicyConfig config, const std::string& weights,
                                                          int workers);
  // The agent for one episode; its policy returns to the pool when the agent is destroyed.
  core::Result<eval::AgentFn> MakeAgent(const episodes::Episode& ep);

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<policy::ActingPolicy>> free_;  // protected by mu_
  friend struct PolicyAgent;
};

}  // namespace law::actor
