add_library(law_geometry geometry.cc)
target_include_directories(law_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_geometry PUBLIC Eigen3::Eigen law_core)
