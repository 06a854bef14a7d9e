add_library(law_sim world.cc world_cache.cc simulator.cc vec_env.cc)
target_include_directories(law_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_sim PUBLIC law_core law_geometry law_scene law_nav law_render law_agent)
