# The learner's torch-free core: the exactly-once ledger, the input contract of
# every sample (ingest), the actor registry and the status mapping. Unit-tested
# without DDS; also compiled by the clang build (tests/fuzz) with its
# thread-safety analysis, and fuzzed there.
add_library(law_learner_core ledger.cc ingestor.cc actor_registry.cc status.cc)
target_include_directories(law_learner_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_learner_core PUBLIC law_wire_contract law_store law_wire law_core PRIVATE nlohmann_json::nlohmann_json)
if(LAW_FUZZ)
  return()  # the clang build (tests/fuzz) takes only the core
endif()

# The learning side: DAgger schedule, trainer over the durable store,
# checkpointer, run directory and the one DAgger iteration driver. Links no
# simulator, renderer or navmesh: the checks in the top CMakeLists.txt fail the
# configure step if a dependency ever pulls one in.
add_library(law_learner_lib schedule.cc batch.cc prefetch.cc trainer.cc checkpointer.cc run_dir.cc open_run.cc dagger_driver.cc)
target_include_directories(law_learner_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_learner_lib PUBLIC law_learner_core law_config law_store law_policy law_episodes
                      PRIVATE law_image nlohmann_json::nlohmann_json)

# law-learner: the service's central process (DDS ingest, schedule, weights).
add_library(law_learner_service actor_channel.cc publisher.cc ingest_loop.cc service.cc)
target_link_libraries(law_learner_service PUBLIC law_learner_lib law_learner_core law_wire PRIVATE law_monitor nlohmann_json::nlohmann_json)
add_executable(law-learner learner_main.cc)
target_link_libraries(law-learner PRIVATE law_allocator law_learner_service law_config CLI11::CLI11)
# law-metrics-exporter: the learner's Prometheus endpoint, as its child process.
add_executable(law-metrics-exporter metrics_exporter_main.cc)
target_link_libraries(law-metrics-exporter PRIVATE law_monitor law_core CLI11::CLI11 nlohmann_json::nlohmann_json)
