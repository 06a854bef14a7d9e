add_library(law_metrics metrics.cc)
target_include_directories(law_metrics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_metrics PUBLIC law_core law_geometry)
