#include "actor/policy_agent.h"

namespace law::actor {

using core::Status;

struct PolicyAgent {
  std::shared_ptr<PolicyPool> pool;
  std::unique_ptr<policy::ActingPolicy> p;
  std::vector<float> depth;
  std::vector<uint8_t> rgb;
  std::vector<int> tokens;
  int prev = -1;
  bool started = false;

  ~PolicyAgent() {
    if (!p) return;
    std::lock_guard<std::mutex> lock(pool->mu_);
    pool->free_.push_back(std::move(p));
  }

  core::Result<sim::Action> Next(const sim::Simulator& s) {
    const auto& cfg = p->config();
    if (!started) {
      p->ResetStates(1);
      LAW_RETURN_IF_ERROR(p->StartEpisode(0, tokens));
      depth.resize(static_cast<size_t>(cfg.depth_size) * cfg.depth_size);
      rgb.resize(static_cast<size_t>(cfg.rgb_size) * cfg.rgb_size * 3);
      started = true;
    }
    LAW_RETURN_IF_ERROR(render::RenderRgbd(s.world().renderer(), s.pose(), cfg.depth_size, cfg.rgb_size,
                                           s.config().camera.hfov_deg, depth.data(), rgb.data()));
    LAW_ASSIGN_OR_RETURN(auto acts, p->Act({0}, {depth.data()}, {rgb.data()}, {prev}, /*sample=*/false, nullptr));
    prev = acts[0];
    return static_cast<sim::Action>(acts[0]);
  }
};

core::Result<std::shared_ptr<PolicyPool>> PolicyPool::Create(policy::PolicyConfig config, const std::string& weights,
                                                             int workers) {
  config = config.ForImport();  // the embeddings and encoders are part of the weights
  auto pool = std::make_shared<PolicyPool>();
  for (int i = 0; i < std::max(1, workers); ++i) {
    LAW_ASSIGN_OR_RETURN(auto p, policy::Policy::Create(config, 0));
    LAW_RETURN_IF_ERROR(p->ImportWeights(weights));
    pool->free_.push_back(std::move(p));
  }
  return pool;
}

core::Result<eval::AgentFn> PolicyPool::MakeAgent(const episodes::Episode& ep) {
  auto agent = std::make_shared<PolicyAgent>();
  agent->pool = shared_from_this();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.empty()) return Status::Internal("no free policy in the pool (more concurrent episodes than workers)");
    agent->p = std::move(free_.back());
    free_.pop_back();
  }
  agent->tokens = ep.instruction_tokens;
  return eval::AgentFn([agent](const sim::Simulator& s) { return agent->Next(s); });
}

}  // namespace law::actor
