add_library(law_render renderer.cc)
target_include_directories(law_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_render PUBLIC law_core law_geometry law_scene law_agent PRIVATE embree)
