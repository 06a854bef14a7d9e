// Process-wide tuning that a binary chooses in its main(), in one place, rather
// than as a side effect of constructing some object.
#pragma once

namespace law::core {

// Keeps large allocations on the heap for reuse: raises glibc malloc's mmap
// threshold (512 MiB) and trim threshold (1 GiB). A training step allocates and
// frees many multi-megabyte activation buffers; with glibc's defaults each one is a
// fresh mmap and munmap whose pages fault in again on first touch, and a profile of
// training showed ~30% of the time in the kernel's page-fault path. The cost is
// resident memory: freed buffers stay mapped. Call it at the start of main() in
// binaries that train (law, law_bench); calling it again has no further effect.
void TuneAllocatorForTraining();

}  // namespace law::core
