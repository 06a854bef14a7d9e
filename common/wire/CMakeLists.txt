# The service's DDS wire: idlc-generated C types (idl/law_wire.idl -> law_wire.h
# in this build directory), their topics and QoS, and a thin C++ layer over
# Cyclone's C API.
idlc_generate(TARGET law_wire_types FILES ${PROJECT_SOURCE_DIR}/idl/law_wire.idl)
add_library(law_wire dds.cc qos.cc)
target_include_directories(law_wire PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(law_wire PUBLIC law_core law_wire_types CycloneDDS::ddsc)
