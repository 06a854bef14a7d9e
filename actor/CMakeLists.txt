# The acting side: the collector (a stepper over the VecEnv), the policy
# evaluation agents, and `law train`'s one-process composition with the
# learner's parts. law-actor and `law` link it.
add_library(law_actor_lib collector.cc policy_agent.cc local_dagger.cc)
target_include_directories(law_actor_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_actor_lib PUBLIC law_sim law_oracle law_eval law_policy law_store law_learner_lib
                      PRIVATE nlohmann_json::nlohmann_json)

# law-actor: the service's collecting / evaluating process.
add_library(law_actor_service service.cc)
target_link_libraries(law_actor_service PUBLIC law_actor_lib law_wire PRIVATE law_monitor nlohmann_json::nlohmann_json)
add_executable(law-actor actor_main.cc)
target_link_libraries(law-actor PRIVATE law_actor_service CLI11::CLI11)
