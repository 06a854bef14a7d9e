// Process-wide tuning that a program chooses where it starts its work (its main()
// or the command it runs), in one place, rather than as a side effect of
// constructing some object. Both settings were measured on the project's 2-core VM
// (docs/BENCHMARKS.md).
#pragma once

namespace law::core {

// For every process that runs the policy (LibTorch on the CPU): call it first thing
// in main() (law, law_bench, the training tests' setup); calling it again has no
// further effect.
//
// - The allocator keeps large blocks on the heap for reuse: glibc malloc's mmap
//   threshold is raised to 512 MiB and its trim threshold to 1 GiB. A training step
//   allocates and frees many multi-megabyte activation buffers; with glibc's
//   defaults each one is a fresh mmap and munmap whose pages fault in again on
//   first touch, and a profile of training showed ~30% of the time in the kernel's
//   page-fault path. The cost is resident memory: freed buffers stay mapped.
// - The BLAS on the calling thread (SetBlasThreads(1)): OpenBLAS keeps its own
//   thread pool whose threads spin and yield between the many small matrix products
//   of a step, competing for the cores with LibTorch's OpenMP threads and with the
//   program's own worker threads.
void TuneProcessForPolicy();

// LibTorch's intra-op threads (OpenMP; the convolutions run in oneDNN on them): one
// per CPU this process may run on, through OMP_NUM_THREADS, which LibTorch reads
// when it first needs threads, so call it before any LibTorch work. Left alone,
// LibTorch counts physical cores and on this VM found one of the two: training ran
// on one core. For processes whose LibTorch work comes from one thread, as training
// does (`law train`, law_bench); not where several threads act at once (`law eval`,
// one policy per worker: two OpenMP threads per worker measured 25% slower than
// one). A user's own OMP_NUM_THREADS is kept.
void GiveLibTorchEveryCpu();

// Sets the number of threads of the BLAS when it is OpenBLAS (the library behind
// libblas.so.3 that Debian's LibTorch calls) and returns true; returns false and
// changes nothing for another BLAS.
bool SetBlasThreads(int threads);

}  // namespace law::core
