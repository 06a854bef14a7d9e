// Process-wide tuning that a program chooses where it starts its work (its main()
// or the command it runs), in one place, rather than as a side effect of
// constructing some object.
#pragma once

namespace law::core {

// Tunes the process for training the policy (LibTorch on the CPU). Call it where a
// process starts to train, before any LibTorch work: `law train` (RunTrain),
// law_bench's main(), the training tests' setup. Not for processes that only act
// from several threads (`law eval`: each worker acts on its own, and two OpenMP
// threads per worker measured 25% slower than one). Calling it again has no further
// effect. Three settings, all measured on the project's 2-core VM (docs/BENCHMARKS.md):
//
// - The allocator keeps large blocks on the heap for reuse: glibc malloc's mmap
//   threshold is raised to 512 MiB and its trim threshold to 1 GiB. A training step
//   allocates and frees many multi-megabyte activation buffers; with glibc's
//   defaults each one is a fresh mmap and munmap whose pages fault in again on
//   first touch, and a profile of training showed ~30% of the time in the kernel's
//   page-fault path. The cost is resident memory: freed buffers stay mapped.
// - LibTorch's intra-op threads (OpenMP; the convolutions run in oneDNN on them):
//   one per CPU this process may run on, through OMP_NUM_THREADS, which LibTorch
//   reads when it first needs threads. Left alone it counts physical cores, and on
//   this VM it found one of the two: training ran on one core. A user's own
//   OMP_NUM_THREADS is kept.
// - The BLAS on the calling thread (SetBlasThreads(1)): OpenBLAS keeps a second
//   thread pool whose threads spin and yield between the many small matrix products
//   of a step, competing with the OpenMP threads for the same cores.
void TuneProcessForTraining();

// Sets the number of threads of the BLAS when it is OpenBLAS (the library behind
// libblas.so.3 that Debian's LibTorch calls) and returns true; returns false and
// changes nothing for another BLAS.
bool SetBlasThreads(int threads);

}  // namespace law::core
