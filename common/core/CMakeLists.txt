add_library(law_core status.cc text.cc log.cc progress.cc thread_pool.cc fileio.cc framing.cc rng.cc crash_point.cc process.cc)
target_include_directories(law_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_core PUBLIC spdlog::spdlog fmt::fmt Threads::Threads PRIVATE utf8cpp ZLIB::ZLIB PkgConfig::ISAL ${CMAKE_DL_LIBS})

# The allocator of the programs that train (allocator.h): jemalloc with
# LAW_JEMALLOC, else the C library's. Only executables link it; an object library,
# so that jemalloc's options (a global variable nothing references) are always in.
if(LAW_JEMALLOC)
  add_library(law_allocator OBJECT allocator_jemalloc.cc)
  target_link_libraries(law_allocator PUBLIC PkgConfig::JEMALLOC)
else()
  add_library(law_allocator OBJECT allocator_glibc.cc)
endif()
target_include_directories(law_allocator PUBLIC ${PROJECT_SOURCE_DIR})
