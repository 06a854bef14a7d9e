// Figures for judging the trainer against the machine, for benchmarks (torch-free
// header): the arithmetic of one training sample, and the sgemm rate of the BLAS
// that LibTorch calls.
#pragma once

#include <memory>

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

}  // namespace law::policy
