# Procedural R2R-like episodes: the nav-graph, the instruction writer and the
# episode/dataset generator (which runs the follower and the LAW oracles in the
# simulator to validate every route).
add_library(law_datagen nav_graph.cc instructions.cc generator.cc)
target_include_directories(law_datagen PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_datagen PUBLIC law_episodes law_scene law_nav law_sim law_oracle law_metrics law_eval)
