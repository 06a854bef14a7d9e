# libFuzzer targets (configured only with -DLAW_FUZZ=ON, by scripts/fuzz.sh into build-fuzz/).
# The fuzzed libraries are built here again with the sanitizers and the fuzzer's coverage
# instrumentation; the rest of the project (LibTorch, DDS, the simulator) is not built at all.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LAW_FUZZ needs clang (libFuzzer is clang's): configure with "
                      "-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 (scripts/fuzz.sh does)")
endif()

# Every object: ASan + UBSan (any UB report aborts, so the fuzzer counts it as a crash) and
# the coverage hooks libFuzzer steers by; only the fuzz binaries link libFuzzer's main.
set(LAW_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all)
add_compile_options(${LAW_FUZZ_SANITIZERS} -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -g
                    -Wall -Wextra -Wno-unused-parameter)
add_link_options(${LAW_FUZZ_SANITIZERS})

foreach(module core agent geometry scene episodes store)
  add_subdirectory(${PROJECT_SOURCE_DIR}/common/${module} ${PROJECT_BINARY_DIR}/common/${module})
endforeach()

# law_fuzz_NAME from NAME_fuzz.cc; its seed corpus is tests/fuzz/corpus/NAME/.
function(law_add_fuzzer name)
  add_executable(law_fuzz_${name} ${name}_fuzz.cc fuzz_input.cc json_substitute.cc)
  target_link_libraries(law_fuzz_${name} PRIVATE nlohmann_json::nlohmann_json protobuf::libprotobuf ${ARGN})
  target_link_options(law_fuzz_${name} PRIVATE -fsanitize=fuzzer)
endfunction()

law_add_fuzzer(trajectory law_store)
law_add_fuzzer(store law_store)
law_add_fuzzer(dataset law_episodes)
find_package(Stb REQUIRED)  # stb_image.h for tinygltf_impl.cc
law_add_fuzzer(scene law_scene TinyGLTF::TinyGLTF Stb::Stb)
target_sources(law_fuzz_scene PRIVATE tinygltf_impl.cc)

# Writes the seed corpora (tests/fuzz/corpus/) from the project's own encoders:
# build-fuzz/bin/law_fuzz_seeds tests/fuzz/corpus
add_executable(law_fuzz_seeds make_seeds.cc fuzz_input.cc)
target_link_libraries(law_fuzz_seeds PRIVATE law_store law_episodes law_scene protobuf::libprotobuf)
