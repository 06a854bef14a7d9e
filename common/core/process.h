// Process-wide tuning that a program chooses where it starts its work (its main()
// or the command it runs), in one place, rather than as a side effect of
// constructing some object. Measured on the project's 2-core VM (docs/BENCHMARKS.md).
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
//
// LibTorch's own threads are set where a program knows what runs beside them
// (policy::SetComputeThreads: the DAgger driver trains on every core, acting runs
// one). See UsePassiveOpenMp for how they wait.
void TuneProcessForPolicy();

// libgomp's threads spin at every barrier waiting for a partner; when another
// process holds a core that partner is descheduled and a two-thread training
// step took 2.4-18x longer than on one thread (measured 2026-12-14 and -21: a
// batch-16 step 1,039 ms on two active-waiting threads beside a busy process,
// 249 ms on one, 306 ms on two passive ones).
// OMP_WAIT_POLICY=PASSIVE makes them sleep instead (the same speed on an idle
// machine here), but libgomp reads it once, when the program loads. So: when
// the variable is unset, this sets it and re-executes the program (same pid,
// arguments and descriptors), once; a user's own OMP_WAIT_POLICY is kept.
// Call it first thing in main() of a program that trains on several threads.
void UsePassiveOpenMp(char** argv);

// Sets the number of threads of the BLAS when it is OpenBLAS (the library behind
// libblas.so.3 that Debian's LibTorch calls) and returns true; returns false and
// changes nothing for another BLAS.
bool SetBlasThreads(int threads);

// SIGINT and SIGTERM set a flag that StopRequested() reads (a service's loops
// poll it and shut down cleanly); a second signal exits at once (code 130).
void InstallStopSignals();
bool StopRequested();

}  // namespace law::core
