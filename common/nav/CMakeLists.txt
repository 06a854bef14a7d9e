add_library(law_nav navmesh.cc follower.cc)
target_include_directories(law_nav PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_nav PUBLIC law_core law_geometry law_scene law_agent PRIVATE Recast::Recast Recast::Detour)
