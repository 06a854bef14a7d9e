# The allocator of the programs that train (allocator.h): jemalloc with
# LAW_JEMALLOC, else the C library's. Only executables link it; an object library,
# so that jemalloc's options (a global variable nothing references) are always in.
if(LAW_JEMALLOC)
  add_library(law_allocator OBJECT jemalloc.cc)
  target_link_libraries(law_allocator PUBLIC PkgConfig::JEMALLOC)
else()
  add_library(law_allocator OBJECT glibc.cc)
endif()
target_include_directories(law_allocator PUBLIC ${PROJECT_SOURCE_DIR})
