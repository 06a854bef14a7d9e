cmake_minimum_required(VERSION 3.22)
project(law_vln LANGUAGES C CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(LAW_BUILD_TESTS "Build the gtest suites" ON)
option(LAW_BUILD_BENCH "Build the Google Benchmark binary" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)

# Every dependency is found here, once. Modules link only what they use.
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(Recast REQUIRED)      # cmake/FindRecast.cmake (Debian ships no config)
find_package(Stb REQUIRED)         # cmake/FindStb.cmake (image write, truetype)
find_package(TinyGLTF REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Torch REQUIRED)
find_package(CycloneDDS REQUIRED)  # ddsc and idlc_generate (Debian: cyclonedds-dev, cyclonedds-tools)
find_package(prometheus-cpp CONFIG REQUIRED)  # common/monitor only

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

add_subdirectory(common)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(tools)

# Layering the service depends on (docs/ARCHITECTURE.md): the learner process
# must not link the simulator, the renderer, the navmesh or their libraries.
include(LawDeps)
law_forbid_links(law_learner_lib law_sim law_render law_nav law_actor_lib embree Recast Detour)
law_forbid_links(law-learner law_sim law_render law_nav law_actor_lib embree Recast Detour)

if(LAW_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LAW_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
