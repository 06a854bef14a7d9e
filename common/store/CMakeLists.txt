# Records (Protocol Buffers) stay inside this module's .cc files.
protobuf_generate_cpp(LAW_PROTO_SRCS LAW_PROTO_HDRS ${PROJECT_SOURCE_DIR}/idl/law_records.proto)
add_library(law_store durable_seqs.cc record_contract.cc trajectory.cc trajectory_store.cc checkpoint.cc ${LAW_PROTO_SRCS})
target_include_directories(law_store PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(law_store PUBLIC law_core law_geometry PRIVATE law_agent protobuf::libprotobuf)
