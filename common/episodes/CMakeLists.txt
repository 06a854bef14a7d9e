# Dataset IO, vocabulary and GloVe (no simulator dependency).
add_library(law_episodes dataset_io.cc vocabulary.cc)
target_include_directories(law_episodes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_episodes PUBLIC law_core law_geometry PRIVATE nlohmann_json::nlohmann_json)
