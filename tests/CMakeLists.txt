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

inhabit_test(idl_test SOURCES idl/heartbeat_test.cpp DEPS inhabit_idl LABELS idl)
inhabit_test(geometry_test SOURCES geometry/navmesh_test.cpp geometry/procedural_test.cpp geometry/scene_io_test.cpp DEPS inhabit_geometry LABELS geometry)
inhabit_test(repo_test SOURCES repo/repo_test.cpp LABELS repo)
