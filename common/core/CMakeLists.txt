add_library(law_core status.cc text.cc log.cc progress.cc thread_pool.cc fileio.cc framing.cc rng.cc crash_point.cc process.cc)
target_include_directories(law_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_core PUBLIC spdlog::spdlog fmt::fmt Threads::Threads PRIVATE utf8cpp ZLIB::ZLIB PkgConfig::ISAL ${CMAKE_DL_LIBS})
