// The policy's side of OpProfiler (perf.h): TrainStep marks its phases, and the
// fused kernels, which call the BLAS without LibTorch's dispatcher, count their
// FLOPs. Both cost an atomic load when no profiler lives. Internal to common/policy.
#pragma once

namespace law::policy {

enum TrainPhase { kPhaseNone = -1, kPhaseForward = 0, kPhaseBackward = 1, kPhaseOptimizer = 2 };
// A TrainStep begins (in its forward phase) on this thread.
void NoteTrainStep();
// The phase this thread's operators belong to (a step's parts run on threads of their own).
void NoteTrainPhase(int phase);
int CurrentTrainPhase();
void NoteKernelFlops(double flops);

}  // namespace law::policy
