# The actor side: collecting DAgger trajectories. law-actor (the DDS service) and
# `law train` (in-process collectors) both use this library.
add_library(law_actor_lib collector.cc)
target_include_directories(law_actor_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_actor_lib PUBLIC law_sim law_oracle law_eval law_policy law_store)
