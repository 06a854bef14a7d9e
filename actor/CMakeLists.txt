# The acting side: the collector (a stepper over the VecEnv), the outbox of
# unacked trajectories and the thread that encodes and writes them (the writer
# is given: no DDS here), the batched policy evaluation (and the per-episode
# agents it replaced, kept as the benchmark's baseline). law-actor and `law`
# link it; it links no trainer or checkpointer (checked in the top CMakeLists.txt).
add_library(law_actor_lib collector.cc outbox.cc sender.cc policy_eval.cc policy_agent.cc)
target_include_directories(law_actor_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_actor_lib PUBLIC law_sim law_oracle law_eval law_policy law_store law_config law_core)

# law-actor: the service's collecting / evaluating process: its wire (learner
# link), the collecting actor and the evaluation actor, and the wiring.
add_library(law_actor_service learner_channel.h learner_link.cc collecting_actor.cc eval_actor.cc service.cc)
target_link_libraries(law_actor_service PUBLIC law_actor_lib law_config law_wire
                      PRIVATE law_wire_contract law_monitor nlohmann_json::nlohmann_json)
add_executable(law-actor actor_main.cc)
target_link_libraries(law-actor PRIVATE law_actor_service law_config CLI11::CLI11)
