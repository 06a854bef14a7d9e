add_library(law_viz topdown_map.cc)
target_include_directories(law_viz PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_viz PUBLIC law_image law_scene law_nav)
