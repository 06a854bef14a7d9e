add_library(law_oracle oracle.cc)
target_include_directories(law_oracle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_oracle PUBLIC law_nav law_episodes law_agent)
