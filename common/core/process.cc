#include "common/core/process.h"

#include <malloc.h>

namespace law::core {

void TuneAllocatorForTraining() {
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace law::core
