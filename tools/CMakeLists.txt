# `law train`'s composition: the actor's Collector in place of actors over DDS,
# driven by the learner's DaggerDriver. Only `law` (and its tests) link it.
add_library(law_local_dagger local_dagger.cc)
target_include_directories(law_local_dagger PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_local_dagger PUBLIC law_learner_lib law_actor_lib law_config)

# The experiment engine: its presets, reading an experiment, its statistics, its
# pre-registration, its summary, pack and report (`law experiment-preset`,
# `law experiment-summary`, `law experiment-pack`, `law experiment-report`,
# `law experiment-power`, `law preregistration`).
add_library(law_experiment json_fields.cc experiment.cc experiment_analysis.cc experiment_report.cc
            experiment_tables.cc experiment_figures.cc experiment_presets.cc experiment_summary.cc experiment_pack.cc
            preregistration.cc
            paper_results.cc)
target_include_directories(law_experiment PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_experiment PUBLIC law_eval law_episodes law_metrics law_sim law_core nlohmann_json::nlohmann_json
                      PRIVATE law_image law_viz law_datagen law_monitor yaml-cpp)

add_executable(law law_main.cc scene_commands.cc sim_commands.cc dataset_commands.cc train_commands.cc store_commands.cc plot_commands.cc top_command.cc
            experiment_commands.cc pretrain_commands.cc)
target_link_libraries(law PRIVATE law_allocator law_scene law_image law_sim law_viz law_datagen law_eval law_experiment law_actor_lib law_learner_lib law_learner_core law_local_dagger law_config law_policy law_render law_store law_monitor law_wire CLI11::CLI11 nlohmann_json::nlohmann_json)
