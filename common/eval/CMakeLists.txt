add_library(law_eval evaluator.cc results_io.cc stats.cc)
target_include_directories(law_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_eval PUBLIC law_episodes law_metrics law_sim law_oracle PRIVATE nlohmann_json::nlohmann_json)
