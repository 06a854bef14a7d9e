// The programs that run the policy (law, law-learner, law-actor) allocate
// through jemalloc when built with LAW_JEMALLOC (the default; off in the
// sanitizer build, whose runtime brings its own allocator). A training step
// makes and frees thousands of small tensors; with glibc's malloc about 12% of
// the learner's training phase was in malloc and free (a profile of `law
// train`, docs/BENCHMARKS.md "The allocator"), with jemalloc the same batches
// train faster. jemalloc runs with freed pages kept (dirty_decay_ms and
// muzzy_decay_ms -1): as TuneProcessForPolicy keeps glibc's heap from being
// trimmed, and because purging them made training several times slower here.
#pragma once

#include <string>

namespace law::core {

// "jemalloc VERSION (dirty_decay_ms -1)" when this program allocates through
// jemalloc with the options above, "glibc malloc" otherwise. Programs log it
// when they start; linking law_allocator is what brings jemalloc in.
std::string AllocatorName();

}  // namespace law::core
