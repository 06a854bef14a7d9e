add_library(law_monitor metrics_log.cc prometheus_exporter.cc exporter_process.cc)
target_include_directories(law_monitor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_monitor PUBLIC law_core nlohmann_json::nlohmann_json PRIVATE prometheus-cpp::core prometheus-cpp::pull)
