include(GoogleTest)

# Shared test helpers: small hand-built meshes and the R2R data path.
add_library(law_testing testing/fixtures.cc)
target_include_directories(law_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_testing PUBLIC law_scene GTest::gtest PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
target_compile_definitions(law_testing PUBLIC LAW_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# Policy fixtures and access to common/policy's internal torch headers (networks.h),
# for tests only: the one target outside common/policy that compiles against torch.
add_library(law_policy_testing testing/policy_fixtures.cc)
target_include_directories(law_policy_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_policy_testing PUBLIC law_policy law_core ${TORCH_LIBRARIES})

# One gtest binary per module: law_add_test(NAME SOURCES... LIBS ... [TIMEOUT seconds per test, 300])
function(law_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE law_testing ${T_LIBS} GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT})
endfunction()

law_add_test(core_test SOURCES core/core_test.cc LIBS law_core ZLIB::ZLIB)
law_add_test(allocator_test SOURCES allocator/allocator_test.cc LIBS law_allocator)
target_compile_definitions(allocator_test PRIVATE LAW_JEMALLOC=$<BOOL:${LAW_JEMALLOC}>)
law_add_test(geometry_test SOURCES geometry/geometry_test.cc LIBS law_geometry)
law_add_test(scene_test SOURCES scene/scene_test.cc LIBS law_scene)
law_add_test(nav_test SOURCES nav/navmesh_test.cc LIBS law_nav)
law_add_test(render_test SOURCES render/renderer_test.cc LIBS law_render law_image)
law_add_test(sim_test SOURCES sim/simulator_test.cc sim/thirdparty_scenes_test.cc LIBS law_sim)
law_add_test(image_test SOURCES image/plot_test.cc LIBS law_image)
law_add_test(viz_test SOURCES viz/topdown_map_test.cc LIBS law_viz)
law_add_test(metrics_test SOURCES metrics/metrics_test.cc LIBS law_metrics)
law_add_test(eval_test SOURCES eval/stats_test.cc eval/no_stop_test.cc LIBS law_eval)
law_add_test(episodes_test SOURCES episodes/episodes_test.cc LIBS law_episodes nlohmann_json::nlohmann_json)
law_add_test(oracle_test SOURCES oracle/oracle_test.cc LIBS law_oracle)
law_add_test(datagen_test SOURCES datagen/datagen_test.cc LIBS law_datagen law_eval nlohmann_json::nlohmann_json)
law_add_test(policy_test SOURCES policy/policy_test.cc policy/networks_test.cc policy/fused_test.cc LIBS law_policy law_policy_testing)
law_add_test(store_test SOURCES store/store_test.cc LIBS law_store)
law_add_test(monitor_test SOURCES monitor/monitor_test.cc LIBS law_monitor)
add_test(NAME prometheus_scrape_test COMMAND ${CMAKE_SOURCE_DIR}/tests/monitor/prometheus_scrape_test.sh $<TARGET_FILE:law-metrics-exporter>)
set_tests_properties(prometheus_scrape_test PROPERTIES TIMEOUT 120)
law_add_test(config_test SOURCES config/config_test.cc LIBS law_config nlohmann_json::nlohmann_json)
law_add_test(learner_core_test SOURCES learner/learner_core_test.cc LIBS law_learner_core nlohmann_json::nlohmann_json)
law_add_test(ingest_loop_test SOURCES learner/ingest_loop_test.cc LIBS law_learner_service)
target_compile_definitions(ingest_loop_test PRIVATE LAW_DDS_CONFIG="file://${CMAKE_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")
law_add_test(learner_test SOURCES learner/learner_test.cc learner/trainer_test.cc learner/dagger_driver_test.cc LIBS law_learner_lib law_policy_testing nlohmann_json::nlohmann_json)
law_add_test(actor_test SOURCES actor/actor_test.cc LIBS law_actor_lib law_datagen)
law_add_test(actor_service_test SOURCES actor/actor_service_test.cc LIBS law_actor_service law_datagen)
# The DAgger learning test trains for a few minutes; under ctest -j2 it shares the cores.
law_add_test(experiment_test SOURCES tools/experiment_test.cc LIBS law_experiment nlohmann_json::nlohmann_json)
target_compile_definitions(experiment_test PRIVATE LAW_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
law_add_test(local_dagger_test SOURCES tools/local_dagger_test.cc LIBS law_local_dagger law_datagen TIMEOUT 900)
add_test(NAME law_cli_test COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/law_cli_test.sh $<TARGET_FILE:law>)
set_tests_properties(law_cli_test PROPERTIES TIMEOUT 300)
add_test(NAME train_resume_test COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/train_resume_test.sh $<TARGET_FILE:law>)
set_tests_properties(train_resume_test PROPERTIES TIMEOUT 600)
add_test(NAME architecture_test COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/cli/architecture_test.py ${CMAKE_SOURCE_DIR})
add_test(NAME doc_paths_test COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/cli/doc_paths_test.py ${CMAKE_SOURCE_DIR})
add_test(NAME architecture_selftest COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/architecture_selftest.sh ${CMAKE_SOURCE_DIR})
add_test(NAME plot_run_test COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/plot_run_test.sh $<TARGET_FILE:law>)
add_test(NAME experiment_report_test COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/experiment_report_test.sh $<TARGET_FILE:law>)
set_tests_properties(experiment_report_test PROPERTIES TIMEOUT 180)
# Every committed experiment report regenerates from its pack alone, byte for byte:
# the pre-registered experiment's (docs/RESULTS.md) and the earlier presets' (history).
function(law_regen_test name pack report images)
  add_test(NAME ${name} COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/results_regen_test.sh $<TARGET_FILE:law>
           ${CMAKE_SOURCE_DIR} ${pack} ${report} ${images})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300)
endfunction()
law_regen_test(results_regen_four_hour_test docs/results/four-hour docs/results/four-hour/RESULTS.md images)
law_regen_test(results_regen_wide_test docs/results/wide docs/results/wide/RESULTS.md images)
law_regen_test(results_regen_wide_stop_test docs/results/wide-stop docs/results/wide-stop/RESULTS.md images)
law_regen_test(results_regen_wide_stop_la_test docs/results/wide-stop-la docs/results/wide-stop-la/RESULTS.md images)
law_regen_test(results_regen_preregistered_test docs/results/preregistered docs/RESULTS.md images/results)
add_test(NAME errors_test COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/errors_test.sh $<TARGET_FILE:law>)
set_tests_properties(errors_test PROPERTIES TIMEOUT 900)
# The DDS wire: unit tests, a separate-process peer (law-wire-check), and the
# paper-size late-joiner test through the shipped Cyclone configuration.
law_add_test(wire_test SOURCES wire/wire_test.cc LIBS law_wire)
target_compile_definitions(wire_test PRIVATE LAW_DDS_CONFIG="file://${CMAKE_SOURCE_DIR}/deploy/cyclonedds/loopback.xml"
                                            LAW_ACK_XCDR2_BE="${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/ack/regress-xcdr2-be-overread")
# A hostile peer built on the IDL alone: C, Cyclone and the idlc-generated types, no project code.
add_executable(law-hostile-peer wire/hostile_peer.c)
target_link_libraries(law-hostile-peer PRIVATE law_wire_types CycloneDDS::ddsc m)
add_executable(law-hostile-learner wire/hostile_learner.c)
target_link_libraries(law-hostile-learner PRIVATE law_wire_types CycloneDDS::ddsc ZLIB::ZLIB)
add_executable(law-test-bad-weights actor/bad_weights.cc)
target_link_libraries(law-test-bad-weights PRIVATE law_policy law_config law_core)
add_executable(law-wire-check wire/wire_check.cc)
target_link_libraries(law-wire-check PRIVATE law_wire law_store law_episodes law_core CLI11::CLI11)
add_test(NAME late_joiner_test COMMAND ${CMAKE_SOURCE_DIR}/tests/wire/late_joiner_test.sh $<TARGET_FILE:law-wire-check> ${CMAKE_SOURCE_DIR})
set_tests_properties(late_joiner_test PROPERTIES TIMEOUT 300)
# The service: learner + actors as processes on loopback (each test its own DDS domain and run names).
set(LAW_SERVICE_ARGS ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR})
add_test(NAME service_e2e_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_e2e_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_e2e_test PROPERTIES TIMEOUT 600)
add_test(NAME service_fault_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_fault_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_fault_test PROPERTIES TIMEOUT 900)
add_test(NAME service_disk_full_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_disk_full_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_disk_full_test PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME service_stuck_actor_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_stuck_actor_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_stuck_actor_test PROPERTIES TIMEOUT 600)
add_test(NAME service_slow_actor_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_slow_actor_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_slow_actor_test PROPERTIES TIMEOUT 600)
add_test(NAME service_hostile_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_hostile_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_hostile_test PROPERTIES TIMEOUT 600)
add_test(NAME actor_hostile_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/actor_hostile_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(actor_hostile_test PROPERTIES TIMEOUT 600)
add_test(NAME fake_actors_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/fake_actors_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(fake_actors_test PROPERTIES TIMEOUT 600)
add_test(NAME driver_parity_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/driver_parity_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(driver_parity_test PROPERTIES TIMEOUT 600)
add_test(NAME service_chaos_test COMMAND ${CMAKE_SOURCE_DIR}/tests/service/service_chaos_test.sh ${LAW_SERVICE_ARGS})
set_tests_properties(service_chaos_test PROPERTIES TIMEOUT 900)
# scripts/experiment-law-vs-goal.sh --preset smoke: runs, evaluations, summary, report, resume (domain 66).
add_test(NAME experiment_smoke_test COMMAND ${CMAKE_SOURCE_DIR}/tests/experiment/experiment_smoke_test.sh $<TARGET_FILE:law> ${CMAKE_SOURCE_DIR})
set_tests_properties(experiment_smoke_test PROPERTIES TIMEOUT 1200)
add_test(NAME experiment_prereg_test COMMAND ${CMAKE_SOURCE_DIR}/tests/experiment/experiment_prereg_test.sh $<TARGET_FILE:law> ${CMAKE_SOURCE_DIR})
set_tests_properties(experiment_prereg_test PROPERTIES TIMEOUT 1200)
# DDS Security (deploy/security/make-identities.sh): a secure run and attacks on it,
# secure runs that must not mix, and what a capture of the wire shows (domains 70-73).
foreach(t secure_service_test secure_isolation_test secure_wire_test)
  add_test(NAME ${t} COMMAND ${CMAKE_SOURCE_DIR}/tests/security/${t}.sh ${LAW_SERVICE_ARGS})
  set_tests_properties(${t} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
# Many hosts: learner and actors in separate network namespaces joined by veth
# pairs and a bridge (tests/netns/; root and ip netns, else skipped with 77):
# deploy/launch.sh over a namespace remote shell, the Slurm scripts, and a
# network partition between the actors and the learner.
foreach(t netns_launch_test netns_slurm_test netns_partition_test netns_secure_test)
  add_test(NAME ${t} COMMAND ${CMAKE_SOURCE_DIR}/tests/netns/${t}.sh ${LAW_SERVICE_ARGS})
  set_tests_properties(${t} PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77)
endforeach()

# Fuzzing (tests/fuzz, scripts/fuzz.sh): fuzz_build builds build-fuzz/ with clang (only the
# libraries the targets read with), then each target runs LAW_FUZZ_SECONDS on its corpus.
# Needs clang-14 and libFuzzer's runtime (Debian: clang-14, libclang-rt-14-dev).
set(LAW_FUZZ_SECONDS 20 CACHE STRING "Seconds each libFuzzer target runs in the test suite (0: no fuzz tests)")
find_program(LAW_FUZZ_CLANG clang++-14)
set(_law_fuzzer_rt "")
if(LAW_FUZZ_CLANG)
  execute_process(COMMAND ${LAW_FUZZ_CLANG} -print-resource-dir OUTPUT_VARIABLE _law_clang_rd
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  set(_law_fuzzer_rt "${_law_clang_rd}/lib/linux/libclang_rt.fuzzer-x86_64.a")
endif()
if(LAW_FUZZ_SECONDS GREATER 0)
  if(NOT EXISTS "${_law_fuzzer_rt}")
    # The suite fails rather than drop the fuzzers (LAW_FUZZ_SECONDS=0 turns them off on purpose).
    message(WARNING "No fuzz tests: clang++-14 or libFuzzer's runtime (libclang-rt-14-dev) is missing")
    add_test(NAME fuzz_build COMMAND sh -c "echo 'FAILED: the fuzz targets cannot be built: clang++-14 or libFuzzer runtime (libclang-rt-14-dev) is missing; scripts/setup.sh installs both, -DLAW_FUZZ_SECONDS=0 skips fuzzing'; exit 1")
  else()
    add_test(NAME fuzz_build COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh --build)
    # One job: the build shares the cores with the other tests ctest runs meanwhile.
    set_tests_properties(fuzz_build PROPERTIES TIMEOUT 1800 FIXTURES_SETUP law_fuzz_build LABELS fuzz
                                               ENVIRONMENT JOBS=1)
    # ack's corpus keeps the input over which Cyclone 0.10.2's deserializer read 256 bytes
    # past its buffer (an Ack encoded XCDR2 big-endian, regress-xcdr2-be-overread): the
    # readers refuse every encoding but XCDR1 before deserializing (wire::CheckDeserialisable).
    foreach(t trajectory store dataset scene trajectory_sample actor_status eval_result learner_status control weights ack)
      add_test(NAME fuzz_${t} COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh --no-build ${LAW_FUZZ_SECONDS} ${t})
      set_tests_properties(fuzz_${t} PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED law_fuzz_build LABELS fuzz)
    endforeach()
  endif()
endif()

# Sanitizers (scripts/test-sanitize.sh, build-asan/): the label sanitize-short marks the
# tests fast enough under ASan + UBSan for CI, and the target law_sanitize_short builds only
# their binaries (LibTorch-free, so the slow LibTorch TUs are not compiled).
set(LAW_SANITIZE_SHORT core_test geometry_test scene_test nav_test render_test sim_test image_test viz_test metrics_test
                       episodes_test oracle_test eval_test datagen_test store_test monitor_test wire_test
                       learner_core_test)
add_custom_target(law_sanitize_short)
add_dependencies(law_sanitize_short ${LAW_SANITIZE_SHORT})
# gtest_discover_tests names its tests only at ctest time, in files that set
# <target>_TESTS; this file is included after them (TEST_INCLUDE_FILES keep their order)
# and labels those lists.
set(_law_labels "")
foreach(t ${LAW_SANITIZE_SHORT})
  string(APPEND _law_labels "if(DEFINED ${t}_TESTS)\n  set_tests_properties(\${${t}_TESTS} PROPERTIES LABELS sanitize-short)\nendif()\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/law_test_labels.cmake "${_law_labels}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/law_test_labels.cmake)
