#include "common/policy/loss.h"

#include <algorithm>

#include "common/policy/policy.h"

namespace law::policy {
namespace {

using torch::Tensor;

// Per episode: sum_t w_t CE_t / sum_t w_t.
Tensor EpisodeCe(const Tensor& logp, const Tensor& actions, const Tensor& w) {
  Tensor ce = -logp.gather(2, actions.unsqueeze(2)).squeeze(2);  // [T, B]
  return (w * ce).sum(0) / w.sum(0).clamp_min(1e-8);
}

}  // namespace

LossTerms ComputeLoss(const Tensor& logits, const Tensor& actions, const Tensor& mask, const Tensor& weights,
                      const Tensor& progress_hat, const Tensor& progress, float alpha, const Tensor& actions2,
                      const Tensor& weights2, const Tensor& has2) {
  Tensor logp = torch::log_softmax(logits, 2);
  Tensor per_episode = EpisodeCe(logp, actions, weights * mask);
  if (actions2.defined()) {
    Tensor second = EpisodeCe(logp, actions2, weights2 * mask);
    per_episode = (per_episode + has2 * second) / (1 + has2);
  }
  LossTerms l;
  l.action = per_episode.mean();
  l.progress = (mask * (progress_hat - progress).pow(2)).sum() / mask.sum().clamp_min(1.0);
  l.total = l.action + alpha * l.progress;
  return l;
}

LossTerms ComputePackedLoss(const Tensor& logits, const Tensor& actions, const Tensor& coef, const Tensor& progress_hat,
                            const Tensor& progress, float alpha, int64_t batch_steps, const Tensor& actions2,
                            const Tensor& coef2) {
  Tensor logp = torch::log_softmax(logits, 1);
  LossTerms l;
  l.action = -(coef * logp.gather(1, actions.unsqueeze(1)).squeeze(1)).sum();
  if (actions2.defined()) l.action = l.action - (coef2 * logp.gather(1, actions2.unsqueeze(1)).squeeze(1)).sum();
  l.progress = (progress_hat - progress).pow(2).sum() / static_cast<double>(std::max<int64_t>(1, batch_steps));
  l.total = l.action + alpha * l.progress;
  return l;
}

double LossFromLogits(const std::vector<std::vector<std::vector<float>>>& logits,
                      const std::vector<std::vector<int>>& actions, const std::vector<std::vector<float>>& progress_hat,
                      const std::vector<std::vector<float>>& progress, const LossParams& params) {
  const int B = static_cast<int>(logits.size());
  int T = 0;
  for (const auto& l : logits) T = std::max(T, static_cast<int>(l.size()));
  Tensor L = torch::zeros({T, B, kNumActions}), A = torch::zeros({T, B}, torch::kLong);
  Tensor M = torch::zeros({T, B}), W = torch::zeros({T, B}), PH = torch::zeros({T, B}), P = torch::zeros({T, B});
  for (int b = 0; b < B; ++b) {
    auto w = StepWeights(actions[b], params);
    for (size_t t = 0; t < logits[b].size(); ++t) {
      for (int k = 0; k < kNumActions; ++k) L[t][b][k] = logits[b][t][k];
      A[t][b] = actions[b][t];
      M[t][b] = 1;
      W[t][b] = w[t];
      PH[t][b] = progress_hat[b][t];
      P[t][b] = progress[b][t];
    }
  }
  return ComputeLoss(L, A, M, W, PH, P, params.progress_alpha).total.item<double>();
}

}  // namespace law::policy
