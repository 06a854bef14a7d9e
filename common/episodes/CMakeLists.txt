# Dataset IO, vocabulary and GloVe (no simulator dependency).
add_library(law_episodes dataset_io.cc vocabulary.cc)
target_include_directories(law_episodes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_episodes PUBLIC law_core law_geometry PRIVATE nlohmann_json::nlohmann_json)

# The procedural episode generator is a second target in this folder: it needs
# the oracle's shortest-path follower, and the oracle needs the Episode type.
add_library(law_episodes_gen nav_graph.cc instructions.cc generator.cc)
target_include_directories(law_episodes_gen PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_episodes_gen PUBLIC law_episodes law_oracle law_sim law_metrics law_eval)
