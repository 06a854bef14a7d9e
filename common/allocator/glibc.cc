// law_allocator without LAW_JEMALLOC: the C library's malloc.
#include "common/allocator/allocator.h"

namespace law::allocator {

std::string Name() { return "glibc malloc"; }

}  // namespace law::allocator
