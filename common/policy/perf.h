// Figures for judging the trainer against the machine, for benchmarks (torch-free
// header): the arithmetic of one training sample, and the sgemm rate of the BLAS
// that LibTorch calls.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/policy/policy.h"

namespace law::policy {

struct SampleFlops {
  double forward = 0;   // one step of one episode, forward pass
  double training = 0;  // forward + backward
};

// Counted from the architecture, 2 FLOPs per multiply-add, in the layers that
// multiply: convolutions, linears, 1x1 convolutions, GRU cells, attention products,
// and the instruction's BiLSTM and text keys once per episode, shared by its `steps`
// steps (`tokens` long). Activations, pooling, softmax and Adam are not counted. The
// backward pass costs twice the forward (a gradient for the input and one for the
// weights, each the forward's size), less the first convolutions' input gradients,
// which are not computed. A TorchScript encoder counts as zero (its cost is unknown).
SampleFlops FlopsPerSample(const PolicyConfig& c, int steps, int tokens);

// C = A * B for square float matrices of side n, through torch::mm (the BLAS LibTorch
// calls: OpenBLAS here, on all its threads).
class SgemmProbe {
 public:
  explicit SgemmProbe(int n);
  ~SgemmProbe();
  void Run();
  double flops() const { return 2.0 * n_ * n_ * n_; }

 private:
  struct Matrices;
  int n_;
  std::unique_ptr<Matrices> m_;
};

// What training steps cost, seen through LibTorch's operator observer (its
// RecordFunction callbacks) while an OpProfiler lives: the operators dispatched
// in each phase of TrainStep (forward: the batch's tensors, the forward pass and
// the loss; backward; optimizer: clipping and Adam), their wall time, and the
// FLOPs the step performs, counted from the shapes of the matrix products and
// convolutions that actually run (a frozen or cached encoder adds nothing it does
// not run) plus those of the policy's fused kernels, which call the BLAS directly.
// One profiler at a time, process-wide; the observer slows every operator, so
// time a step's rate without it.
struct OpTotals {
  std::string name;
  int64_t calls = 0;
  double seconds = 0;  // inclusive wall time
  double flops = 0;    // of this operator and the operators it called
};
struct PhaseTotals {
  int64_t ops = 0;         // operators called from the policy's code (the top of each dispatch)
  int64_t dispatched = 0;  // every operator dispatched, also those nested in others
  double seconds = 0;      // wall time of the top-level operators
  double flops = 0;
};
struct OpProfile {
  int64_t steps = 0;  // TrainStep calls seen
  PhaseTotals forward, backward, optimizer;
  std::vector<OpTotals> ops;  // the top-level operators, most time first
  double flops() const { return forward.flops + backward.flops + optimizer.flops; }
};
class OpProfiler {
 public:
  OpProfiler();  // starts observing (a second live profiler aborts)
  ~OpProfiler();
  OpProfiler(const OpProfiler&) = delete;
  OpProfiler& operator=(const OpProfiler&) = delete;
  OpProfile Read() const;  // the totals so far

 private:
  uint64_t handle_;
};

}  // namespace law::policy
