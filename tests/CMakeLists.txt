include(GoogleTest)

# inhabit_test(<name> SOURCES ... DEPS ...): one gtest binary, registered test by test with ctest.
function(inhabit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    INHABIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    INHABIT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  inhabit_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

inhabit_test(idl_test SOURCES idl/heartbeat_test.cpp idl/service_test.cpp idl/safe_type_test.cpp DEPS inhabit_dds LABELS idl)
inhabit_test(geometry_test SOURCES geometry/navmesh_test.cpp geometry/procedural_test.cpp geometry/scene_io_test.cpp geometry/sdf_test.cpp geometry/navmesh_cache_test.cpp geometry/affordance_test.cpp DEPS inhabit_geometry LABELS geometry)
inhabit_test(motion_test SOURCES motion/body_test.cpp motion/bvh_test.cpp motion/dataset_test.cpp motion/primitives_test.cpp motion/locomotion_test.cpp motion/gltf_test.cpp motion/goal_body_test.cpp motion/interaction_test.cpp motion/sequence_test.cpp DEPS inhabit_motion assimp::assimp LABELS motion)
inhabit_test(repo_test SOURCES repo/repo_test.cpp LABELS repo)

# The loader + navmesh fuzz target: replayed on deterministic inputs in every test run; with
# -DINHABIT_FUZZ=ON (clang, the fuzz preset) it is a libFuzzer binary instead.
add_executable(inhabit-fuzz-navmesh fuzz/navmesh_fuzz.cpp)
target_link_libraries(inhabit-fuzz-navmesh PRIVATE inhabit_geometry)
inhabit_target_defaults(inhabit-fuzz-navmesh)
if(INHABIT_FUZZ)
  target_compile_definitions(inhabit-fuzz-navmesh PRIVATE INHABIT_LIBFUZZER)
  target_compile_options(inhabit-fuzz-navmesh PRIVATE -fsanitize=fuzzer)
  target_link_options(inhabit-fuzz-navmesh PRIVATE -fsanitize=fuzzer)
else()
  add_test(NAME fuzz_replay.navmesh COMMAND inhabit-fuzz-navmesh 300)
  set_tests_properties(fuzz_replay.navmesh PROPERTIES LABELS geometry PASS_REGULAR_EXPRESSION "without a crash")
endif()
# One fuzz target per DDS topic type (its reader, SafeType): replayed on a deterministic corpus in
# every test run; libFuzzer binaries with -DINHABIT_FUZZ=ON.
set(INHABIT_FUZZ_TYPES SceneLoadRequest SceneInfo SynthesisRequest Status SkeletonDescription MotionFrame
    CancelRequest ReplayRequest Heartbeat)
foreach(type ${INHABIT_FUZZ_TYPES})
  string(TOLOWER ${type} lower)
  add_executable(inhabit-fuzz-${lower} fuzz/sample_fuzz.cpp)
  target_link_libraries(inhabit-fuzz-${lower} PRIVATE inhabit_dds)
  target_compile_definitions(inhabit-fuzz-${lower} PRIVATE INHABIT_FUZZ_TYPE=${type})
  inhabit_target_defaults(inhabit-fuzz-${lower})
  if(INHABIT_FUZZ)
    target_compile_definitions(inhabit-fuzz-${lower} PRIVATE INHABIT_LIBFUZZER)
    target_compile_options(inhabit-fuzz-${lower} PRIVATE -fsanitize=fuzzer)
    target_link_options(inhabit-fuzz-${lower} PRIVATE -fsanitize=fuzzer)
  else()
    add_test(NAME fuzz_replay.${lower} COMMAND inhabit-fuzz-${lower} 2000)
    set_tests_properties(fuzz_replay.${lower} PROPERTIES LABELS idl PASS_REGULAR_EXPRESSION "without a crash")
  endif()
endforeach()

inhabit_test(server_test SOURCES server/registry_test.cpp DEPS inhabit_server LABELS server)

# The service as separate processes (inhabitd, the inhabit CLI, this test as a client) over DDS.
# inhabit-test-peer: a participant that sends what Inhabit never would (raw bytes, frames before
# their skeleton), as a process of its own.
add_executable(inhabit-test-peer service/test_peer.cpp)
target_link_libraries(inhabit-test-peer PRIVATE inhabit_dds)
inhabit_target_defaults(inhabit-test-peer)
inhabit_test(service_test SOURCES service/service_process_test.cpp service/reliability_test.cpp
  DEPS inhabit_client inhabit_dds inhabit_motion nlohmann_json::nlohmann_json LABELS service)
target_compile_definitions(service_test PRIVATE INHABIT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  INHABIT_TEST_PEER="$<TARGET_FILE:inhabit-test-peer>")
add_dependencies(service_test inhabitd inhabit inhabit-test-peer)

# Interop: a Cyclone DDS subscriber (a peer we did not write) receives inhabitd's frames over UDP.
find_package(CycloneDDS QUIET)
if(CycloneDDS_FOUND)
  enable_language(C)
  idlc_generate(TARGET inhabit_cyclone_types FILES ${PROJECT_SOURCE_DIR}/idl/Service.idl
                ${PROJECT_SOURCE_DIR}/idl/Heartbeat.idl INCLUDES ${PROJECT_SOURCE_DIR}/idl)
  add_executable(inhabit-cyclone-listen interop/cyclone_listen.c)
  target_link_libraries(inhabit-cyclone-listen PRIVATE inhabit_cyclone_types CycloneDDS::ddsc)
  target_compile_definitions(service_test PRIVATE INHABIT_CYCLONE_LISTEN="$<TARGET_FILE:inhabit-cyclone-listen>")
  add_dependencies(service_test inhabit-cyclone-listen)
else()
  message(STATUS "Cyclone DDS not found (cyclonedds-dev, cyclonedds-tools): the interop test will skip")
endif()
