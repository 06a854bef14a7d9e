# The training configuration (YAML with --set overrides) that the learner, the
# actors and `law train` read: one target, so an actor reads its config without
# linking the learner.
add_library(law_config train_config.cc)
target_include_directories(law_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_config PUBLIC law_core law_policy PRIVATE yaml-cpp)
