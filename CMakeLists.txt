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
# A separate build directory (scripts/fuzz.sh: build-fuzz/, clang only) with the libFuzzer
# targets of tests/fuzz and only the LibTorch-free libraries they fuzz; nothing else.
option(LAW_JEMALLOC "Link the programs that train (law, law-learner) with jemalloc (common/allocator/allocator.h)" ON)
option(LAW_FUZZ "Build only the libFuzzer targets (tests/fuzz) with clang, ASan and UBSan" OFF)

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
find_package(PkgConfig REQUIRED)
# ISA-L: zlib's CRC-32 (same polynomial and values) at ~10x zlib's speed, which the
# learner's ingest needs (docs/BENCHMARKS.md "Service"). Debian: libisal-dev.
pkg_check_modules(ISAL REQUIRED IMPORTED_TARGET libisal)
if(LAW_JEMALLOC AND (LAW_FUZZ OR CMAKE_CXX_FLAGS MATCHES "-fsanitize"))
  set(LAW_JEMALLOC OFF)  # a sanitizer's runtime brings its own allocator
endif()
if(LAW_JEMALLOC)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)  # Debian: libjemalloc-dev
endif()
find_package(TinyGLTF REQUIRED)
find_package(utf8cpp REQUIRED)  # UTF-8 checks of text peers send (Debian: libutfcpp-dev)
find_package(Protobuf REQUIRED)
if(LAW_FUZZ)
  # The fuzzed libraries (core, geometry, scene, episodes, store, wire, the
  # learner's core) need what is found above and Cyclone DDS.
  find_package(CycloneDDS REQUIRED)
  add_subdirectory(tests/fuzz)
  return()
endif()
find_package(embree 3 REQUIRED)
find_package(Recast REQUIRED)      # cmake/FindRecast.cmake (Debian ships no config)
find_package(Stb REQUIRED)         # cmake/FindStb.cmake (image write, truetype)
# LibTorch: Debian's libtorch-dev (CPU only) by default. Another LibTorch, e.g. an upstream
# CUDA build from pytorch.org, through -DTorch_DIR=/path/to/libtorch/share/cmake/Torch
# (README, "GPU"); a CUDA LibTorch's config also needs the CUDA toolkit it was built for.
set(LAW_REQUESTED_TORCH_DIR "${Torch_DIR}")
find_package(Torch REQUIRED)
# The BLAS LibTorch calls (Debian: libblas-dev for the link, OpenBLAS at run time through
# the libblas.so.3 alternative): the policy's fused kernels call its sgemm directly.
find_package(BLAS REQUIRED)
# A Torch_DIR without a TorchConfig.cmake makes find_package search elsewhere and silently
# take Debian's CPU LibTorch: refuse that instead.
if(LAW_REQUESTED_TORCH_DIR)
  get_filename_component(_law_requested "${LAW_REQUESTED_TORCH_DIR}" REALPATH)
  get_filename_component(_law_found "${Torch_DIR}" REALPATH)
  if(NOT _law_requested STREQUAL _law_found)
    message(FATAL_ERROR "Torch_DIR=${LAW_REQUESTED_TORCH_DIR} holds no TorchConfig.cmake "
                        "(find_package found ${Torch_DIR} instead); point it at <libtorch>/share/cmake/Torch.")
  endif()
endif()
# The other C++ libraries are Debian's, built with the C++11 libstdc++ ABI, and std::string
# crosses law_policy's boundary: a pre-C++11-ABI LibTorch would fail at link time.
if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=0")
  message(FATAL_ERROR "The LibTorch in ${Torch_DIR} uses the pre-C++11 libstdc++ ABI; "
                      "use the cxx11 ABI LibTorch (libtorch-cxx11-abi-*.zip).")
endif()
if(CAFFE2_USE_CUDA)
  set(LAW_TORCH_CUDA "with CUDA")
else()
  set(LAW_TORCH_CUDA "CPU only")
endif()
message(STATUS "LibTorch ${Torch_VERSION} (${LAW_TORCH_CUDA}): ${Torch_DIR}")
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
# An actor collects and acts: it links no trainer, checkpointer or DAgger driver.
law_forbid_links(law-actor law_learner_lib law_local_dagger)

if(LAW_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LAW_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
