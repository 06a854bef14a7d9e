add_library(law_scene mesh.cc semantics.cc house_generator.cc furniture.cc gltf_io.cc)
target_include_directories(law_scene PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_scene PUBLIC law_core law_geometry
                      PRIVATE nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF)
