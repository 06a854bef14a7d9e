// The VLN-CE training loss on tensors. Internal to common/policy (includes torch).
#pragma once

#include <torch/torch.h>

namespace law::policy {

struct LossTerms {
  torch::Tensor total, action, progress;
};

// logits [T, B, A], actions [T, B] long, mask [T, B] float (valid steps), weights [T, B]
// (inflection), progress_hat / progress [T, B]. Per episode b: sum_t w_t CE_t / sum_t w_t,
// averaged over episodes, plus alpha * the masked MSE of progress. With second labels
// (actions2, weights2, has2 [B] = 1 where an episode has them), an episode's action loss
// is the mean of its two label sets' losses.
LossTerms ComputeLoss(const torch::Tensor& logits, const torch::Tensor& actions, const torch::Tensor& mask,
                      const torch::Tensor& weights, const torch::Tensor& progress_hat, const torch::Tensor& progress,
                      float alpha, const torch::Tensor& actions2 = {}, const torch::Tensor& weights2 = {},
                      const torch::Tensor& has2 = {});

// The same loss on episodes packed one after another (no padding), or its share
// from some of a batch's episodes (the shares add up to the batch's loss): logits
// [rows, A], actions [rows] long, coef [rows] each step's share of the batch's action
// loss (w_t / (B sum_t' w_t'), halved for an episode with second labels),
// progress_hat / progress [rows], batch_steps the batch's steps (the progress MSE's
// denominator); actions2 / coef2 the second labels' (undefined: none).
LossTerms ComputePackedLoss(const torch::Tensor& logits, const torch::Tensor& actions, const torch::Tensor& coef,
                            const torch::Tensor& progress_hat, const torch::Tensor& progress, float alpha,
                            int64_t batch_steps, const torch::Tensor& actions2 = {}, const torch::Tensor& coef2 = {});

}  // namespace law::policy
