// The training path's kernels: the recurrent and per-episode parts of the CMA
// network over episodes packed one after another, without padding, each a
// custom autograd function whose forward and backward loop over time in C++ on
// the raw buffers (the BLAS for the products, Eigen for the gates) instead of
// dispatching a dozen LibTorch operators per step and direction. Internal to
// common/policy (includes torch); CPU and float only (NetImpl::ForwardPacked
// decides where they run). tests/policy/fused_test.cc holds them to the eager
// LibTorch modules: outputs and gradients.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace law::policy {

// Episodes packed one after another (episode-major): episode b holds the rows
// [start[b], start[b] + length[b]) of a [rows, C] tensor, its step t at start[b] + t.
struct Packing {
  explicit Packing(std::vector<int64_t> lengths);  // every length >= 1
  int64_t episodes() const { return static_cast<int64_t>(length.size()); }
  std::vector<int64_t> start, length;
  int64_t rows = 0, longest = 0;
  // The episodes longest first (ties: lower index first), and how many are still
  // running at step t (active[t] of them, a prefix of `order`).
  std::vector<int64_t> order, active;
  // The episode of each row, [rows] long (for per-episode sums).
  torch::Tensor EpisodeOfRow() const;
};

// A GRU layer's recurrence over packed episodes (PyTorch's gate order r, z, n):
// gi [rows, 3H] the input side W_ih x + b_ih of every step, h0 [B, H] -> the
// states [rows, H]. Each episode starts from its row of h0.
torch::Tensor GruRecurrence(const torch::Tensor& gi, const torch::Tensor& h0, const torch::Tensor& w_hh,
                            const torch::Tensor& b_hh, const Packing& p);

// An LSTM layer's recurrence (gate order i, f, g, o) from zero states: gi [rows, 4H]
// -> the hidden states [rows, H]; `reverse` runs each episode from its last row
// to its first (a bidirectional LSTM's second direction).
torch::Tensor LstmRecurrence(const torch::Tensor& gi, const torch::Tensor& w_hh, const torch::Tensor& b_hh,
                             const Packing& p, bool reverse);

// Scaled dot-product attention within each episode: the rows of episode b in
// q [rows_q, C] (packed by pq) attend over its rows in k [rows_kv, C] and
// v [rows_kv, V] (packed by pkv): softmax(q_b k_b^T / sqrt(C)) v_b -> [rows_q, V].
torch::Tensor EpisodeAttention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                               const Packing& pq, const Packing& pkv);

}  // namespace law::policy
