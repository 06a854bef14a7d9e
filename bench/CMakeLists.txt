add_executable(law_bench law_bench.cc)
target_link_libraries(law_bench PRIVATE law_sim law_datagen law_oracle law_policy law_store law_learner_lib benchmark::benchmark nlohmann_json::nlohmann_json)
