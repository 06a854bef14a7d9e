// The allocator of the programs that run the policy (common/allocator/allocator.h).
#include "common/allocator/allocator.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>

#if LAW_JEMALLOC
#include <jemalloc/jemalloc.h>
#endif

namespace law::allocator {
namespace {

#if LAW_JEMALLOC
uint64_t ThreadAllocated() {
  uint64_t bytes = 0;
  size_t size = sizeof(bytes);
  EXPECT_EQ(mallctl("thread.allocated", &bytes, &size, nullptr, 0), 0);
  return bytes;
}
#endif

TEST(Allocator, LinkingItReplacesMallocWithTheConfiguredOne) {
  const std::string name = Name();
#if LAW_JEMALLOC
  EXPECT_EQ(name.rfind("jemalloc 5.", 0), 0u) << name;
  EXPECT_NE(name.find("(dirty_decay_ms -1)"), std::string::npos) << name;  // the compiled-in options took
  // Plain malloc (what LibTorch calls) goes through jemalloc: its count of this
  // thread's allocated bytes grows by the block.
  const uint64_t before = ThreadAllocated();
  void* volatile block = std::malloc(1 << 20);
  ASSERT_NE(block, nullptr);
  EXPECT_GE(ThreadAllocated() - before, uint64_t{1} << 20);
  std::free(block);
#else
  EXPECT_EQ(name, "glibc malloc");
#endif
}

}  // namespace
}  // namespace law::allocator
