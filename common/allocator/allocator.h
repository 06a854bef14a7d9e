// The programs that train (law, law-learner) allocate through jemalloc when
// built with LAW_JEMALLOC (the default; off in the sanitizer and fuzz builds,
// whose runtime brings its own allocator). A training step makes and frees
// thousands of small tensors; a profile of `law train`'s training phase had 12%
// of its samples in glibc's malloc and free, and with jemalloc the same training
// runs 1.05-1.10x the samples/s (alternated runs, 2026-12-22; docs/BENCHMARKS.md,
// "A training step", re-measures it in every bench.sh run, not alternated). law-actor
// stays on glibc: with jemalloc it collected 2-4% fewer labelled steps/s.
// jemalloc runs with freed pages kept (dirty_decay_ms and muzzy_decay_ms -1),
// as TuneProcessForPolicy keeps glibc's heap from being trimmed: with its default
// decay (or 30 s) training ran several times slower here.
#pragma once

#include <string>

namespace law::allocator {

// "jemalloc VERSION (dirty_decay_ms -1)" when this program allocates through
// jemalloc with the options above, "glibc malloc" otherwise. law train and
// law-learner log it when they start; linking law_allocator is what brings
// jemalloc in.
std::string Name();

}  // namespace law::allocator
