# The learner side: training config, DAgger schedule and the trainer loop over
# the durable store. law-learner (the DDS service) and `law train` both use it.
add_library(law_learner_lib train_config.cc dagger_trainer.cc policy_agent.cc)
target_include_directories(law_learner_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_learner_lib PUBLIC law_actor_lib law_store law_policy law_eval PRIVATE law_image yaml-cpp nlohmann_json::nlohmann_json)
