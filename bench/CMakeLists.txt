# bench/: benchmarks. Table-printing binaries report ratios against a peer measured in the same run.

# Recast/Detour (librecast-dev) is a bench-only peer; it ships no CMake config or pkg-config.
find_path(RECAST_INCLUDE_DIR Recast.h PATH_SUFFIXES recastnavigation REQUIRED)
find_library(RECAST_LIBRARY Recast REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
add_library(recast_peer INTERFACE)
target_include_directories(recast_peer SYSTEM INTERFACE ${RECAST_INCLUDE_DIR})
target_link_libraries(recast_peer INTERFACE ${DETOUR_LIBRARY} ${RECAST_LIBRARY})

# inhabit_bench(<name> <source> DEPS ...): a benchmark binary that can find the repository and ../shared.
function(inhabit_bench name source)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} CLI11::CLI11 fmt::fmt)
  target_compile_definitions(${name} PRIVATE INHABIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    INHABIT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  inhabit_target_defaults(${name})
endfunction()

inhabit_bench(inhabit-bench-navmesh navmesh_bench.cpp DEPS inhabit_geometry recast_peer)
inhabit_bench(inhabit-bench-sdf sdf_bench.cpp DEPS inhabit_geometry)
inhabit_bench(inhabit-bench-primitives primitives_bench.cpp DEPS inhabit_motion)
inhabit_bench(inhabit-bench-locomotion locomotion_bench.cpp DEPS inhabit_motion)
inhabit_bench(inhabit-bench-service service_bench.cpp DEPS inhabit_server inhabit_client)
