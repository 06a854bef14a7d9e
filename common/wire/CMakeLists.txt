# The service's DDS wire: idlc-generated C types (idl/law_wire.idl -> law_wire.h
# in this build directory), their topics and QoS, and a thin C++ layer over
# Cyclone's C API.
# idlc_generate makes an INTERFACE target whose generated law_wire.c is compiled
# into every target that links it: it is linked PRIVATE here, so law_wire alone
# compiles it, and only the generated header's directory is passed on.
idlc_generate(TARGET law_wire_types FILES ${PROJECT_SOURCE_DIR}/idl/law_wire.idl)
add_library(law_wire dds.cc cdr.cc qos.cc protocol.cc receive_guard.cc topics.h)
target_include_directories(law_wire PUBLIC ${PROJECT_SOURCE_DIR}
                           $<TARGET_PROPERTY:law_wire_types,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(law_wire PUBLIC law_core CycloneDDS::ddsc PRIVATE law_wire_types)
# The shipped loopback configuration, compiled in: the service's default when
# CYCLONEDDS_URI is unset (Cyclone takes an XML fragment in place of a file URI).
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml LAW_LOOPBACK_XML)
string(REGEX REPLACE "<\\?xml[^>]*\\?>" "" LAW_LOOPBACK_XML "${LAW_LOOPBACK_XML}")
configure_file(default_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/default_config.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml)
target_include_directories(law_wire PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

# The wire contract: the checks every sample read off the wire passes first
# (contract.h), over the store's record contract. Its own target, above the
# store: the learner's core, the actor's link and `law top` link it.
add_library(law_wire_contract contract.cc)
target_link_libraries(law_wire_contract PUBLIC law_wire law_store law_core)
