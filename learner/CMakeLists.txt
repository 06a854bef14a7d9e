# The learning side: training config, DAgger schedule, trainer over the durable
# store, checkpointer, run directory. Links no simulator, renderer or navmesh:
# the check below fails the configure step if a dependency ever pulls one in.
add_library(law_learner_lib train_config.cc schedule.cc batch.cc prefetch.cc trainer.cc checkpointer.cc run_dir.cc)
target_include_directories(law_learner_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_learner_lib PUBLIC law_store law_policy law_episodes
                      PRIVATE law_image yaml-cpp nlohmann_json::nlohmann_json)

# law-learner: the service's central process (DDS ingest, schedule, weights).
add_library(law_learner_service service.cc)
target_link_libraries(law_learner_service PUBLIC law_learner_lib law_wire PRIVATE law_monitor nlohmann_json::nlohmann_json)
add_executable(law-learner learner_main.cc)
target_link_libraries(law-learner PRIVATE law_learner_service CLI11::CLI11)
# law-metrics-exporter: the learner's Prometheus endpoint, as its child process.
add_executable(law-metrics-exporter metrics_exporter_main.cc)
target_link_libraries(law-metrics-exporter PRIVATE law_monitor law_core CLI11::CLI11 nlohmann_json::nlohmann_json)
