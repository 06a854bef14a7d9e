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

# clang's thread-safety analysis of every annotated lock (common/core/mutex.h:
# which member each mutex guards, which function needs it): a finding fails the build.
add_compile_options(-Wthread-safety -Werror=thread-safety)

foreach(module core agent geometry scene episodes store wire)
  add_subdirectory(${PROJECT_SOURCE_DIR}/common/${module} ${PROJECT_BINARY_DIR}/common/${module})
endforeach()
add_subdirectory(${PROJECT_SOURCE_DIR}/learner ${PROJECT_BINARY_DIR}/learner)  # law_learner_core only
# Compiled, never linked (they need LibTorch): the learner's wiring, for the
# analysis of the lock its ingest thread and its schedule share.
add_library(law_thread_safety_check OBJECT ${PROJECT_SOURCE_DIR}/learner/ingest_loop.cc
                                           ${PROJECT_SOURCE_DIR}/learner/service.cc)
target_link_libraries(law_thread_safety_check PRIVATE law_learner_core nlohmann_json::nlohmann_json)

# law_fuzz_NAME from NAME_fuzz.cc; its seed corpus is tests/fuzz/corpus/NAME/.
function(law_add_fuzzer name)
  add_executable(law_fuzz_${name} ${name}_fuzz.cc fuzz_input.cc json_substitute.cc)
  target_link_libraries(law_fuzz_${name} PRIVATE nlohmann_json::nlohmann_json protobuf::libprotobuf ${ARGN})
  target_link_options(law_fuzz_${name} PRIVATE -fsanitize=fuzzer)
endfunction()

law_add_fuzzer(trajectory law_store)
# The samples the learner and `law top` read off the wire: the in-place
# trajectory parser and the contract (trajectory_sample), and each status and
# result type through Cyclone's own deserialiser, then the contract.
law_add_fuzzer(trajectory_sample law_learner_core)
foreach(t actor_status eval_result learner_status control weights ack)
  law_add_fuzzer(${t} law_learner_core)
  target_sources(law_fuzz_${t} PRIVATE cdr_sample.cc)
  target_compile_definitions(law_fuzz_${t} PRIVATE LAW_FUZZ_DDS_CONFIG="file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")
endforeach()
law_add_fuzzer(store law_store)
law_add_fuzzer(dataset law_episodes)
find_package(Stb REQUIRED)  # stb_image.h for tinygltf_impl.cc
law_add_fuzzer(scene law_scene TinyGLTF::TinyGLTF Stb::Stb)
target_sources(law_fuzz_scene PRIVATE tinygltf_impl.cc)

# Writes the seed corpora (tests/fuzz/corpus/) from the project's own encoders:
# build-fuzz/bin/law_fuzz_seeds tests/fuzz/corpus
add_executable(law_fuzz_seeds make_seeds.cc fuzz_input.cc cdr_sample.cc)
target_link_libraries(law_fuzz_seeds PRIVATE law_store law_episodes law_scene law_learner_core protobuf::libprotobuf)
target_compile_definitions(law_fuzz_seeds PRIVATE LAW_FUZZ_DDS_CONFIG="file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")
