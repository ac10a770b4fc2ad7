# DDS types. fastddsgen generates C++ at build time into the build tree; nothing generated is
# committed. The generated code is compiled without our warning flags (we do not own it).

set(INHABIT_IDL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/Heartbeat.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/Service.idl
)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/inhabit/idl)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_sources)
foreach(idl ${INHABIT_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  set(outs ${gen_dir}/${stem}.h ${gen_dir}/${stem}.cxx
           ${gen_dir}/${stem}PubSubTypes.h ${gen_dir}/${stem}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
    COMMAND ${FASTDDSGEN} -replace -I ${CMAKE_CURRENT_SOURCE_DIR} -d ${gen_dir} ${idl}
    DEPENDS ${INHABIT_IDL_FILES}
    COMMENT "fastddsgen ${stem}.idl"
    VERBATIM)
  list(APPEND gen_sources ${gen_dir}/${stem}.cxx ${gen_dir}/${stem}PubSubTypes.cxx)
endforeach()

add_library(inhabit_idl ${gen_sources})
add_library(inhabit::inhabit_idl ALIAS inhabit_idl)
# Clients include <inhabit/idl/Heartbeat.h>, <inhabit/idl/Service.h>; the generated files include each other by bare name.
target_include_directories(inhabit_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(inhabit_idl PUBLIC fastrtps fastcdr)
set_target_properties(inhabit_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(INHABIT_FUZZ)
  # The readers' code the topic fuzz targets drive: coverage-instrumented so libFuzzer can steer into it.
  target_compile_options(inhabit_idl PRIVATE -fsanitize=fuzzer-no-link)
endif()

# The DDS wiring both sides share (topics, type names, QoS, RAII wrappers): code we own, so it is a
# separate library with our warnings.
inhabit_library(inhabit_dds SOURCES src/dds.cpp DEPS inhabit_idl)
