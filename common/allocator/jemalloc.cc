// law_allocator with LAW_JEMALLOC: jemalloc's compiled-in options and the name.
#include <jemalloc/jemalloc.h>

#include <string>

#include "common/allocator/allocator.h"

// Read by jemalloc when it initialises (before main): see allocator.h.
extern "C" {
__attribute__((used)) const char* malloc_conf = "dirty_decay_ms:-1,muzzy_decay_ms:-1";
}

namespace law::allocator {

std::string Name() {
  const char* version = nullptr;
  ssize_t decay = 0;
  size_t size = sizeof(version);
  if (mallctl("version", &version, &size, nullptr, 0) != 0 || version == nullptr) return "jemalloc (version unknown)";
  size = sizeof(decay);
  if (mallctl("opt.dirty_decay_ms", &decay, &size, nullptr, 0) != 0) decay = 0;
  return std::string("jemalloc ") + version + " (dirty_decay_ms " + std::to_string(decay) + ")";
}

}  // namespace law::allocator
