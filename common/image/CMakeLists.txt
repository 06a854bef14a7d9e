add_library(law_image image.cc canvas.cc plot.cc)
target_include_directories(law_image PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_image PUBLIC law_core PRIVATE Stb::Stb)
