# Header-only: action ids and agent constants.
add_library(law_agent INTERFACE)
target_include_directories(law_agent INTERFACE ${PROJECT_SOURCE_DIR})
