# The only module that includes torch: include dirs and flags stay PRIVATE.
add_library(law_policy config.cc networks.cc fused.cc loss.cc torch_policy.cc perf.cc encoder_pretrain.cc)
target_include_directories(law_policy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_policy PUBLIC law_core law_agent PRIVATE law_episodes nlohmann_json::nlohmann_json Eigen3::Eigen BLAS::BLAS ${TORCH_LIBRARIES})
target_compile_options(law_policy PRIVATE -Wno-unused-variable -Wno-sign-compare)
