// law_allocator without LAW_JEMALLOC: the C library's malloc.
#include "common/core/allocator.h"

namespace law::core {

std::string AllocatorName() { return "glibc malloc"; }

}  // namespace law::core
