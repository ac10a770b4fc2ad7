# bench/: benchmarks. Table-printing binaries report ratios against a peer measured in the same run.

# Recast/Detour (librecast-dev) is a bench-only peer; it ships no CMake config or pkg-config.
find_path(RECAST_INCLUDE_DIR Recast.h PATH_SUFFIXES recastnavigation REQUIRED)
find_library(RECAST_LIBRARY Recast REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
add_library(recast_peer INTERFACE)
target_include_directories(recast_peer SYSTEM INTERFACE ${RECAST_INCLUDE_DIR})
target_link_libraries(recast_peer INTERFACE ${DETOUR_LIBRARY} ${RECAST_LIBRARY})

add_executable(inhabit-bench-navmesh navmesh_bench.cpp)
target_link_libraries(inhabit-bench-navmesh PRIVATE inhabit_geometry recast_peer CLI11::CLI11 fmt::fmt)
target_compile_definitions(inhabit-bench-navmesh PRIVATE INHABIT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
inhabit_target_defaults(inhabit-bench-navmesh)

add_executable(inhabit-bench-sdf sdf_bench.cpp)
target_link_libraries(inhabit-bench-sdf PRIVATE inhabit_geometry CLI11::CLI11 fmt::fmt)
target_compile_definitions(inhabit-bench-sdf PRIVATE INHABIT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
inhabit_target_defaults(inhabit-bench-sdf)

add_executable(inhabit-bench-primitives primitives_bench.cpp)
target_link_libraries(inhabit-bench-primitives PRIVATE inhabit_motion CLI11::CLI11 fmt::fmt)
target_compile_definitions(inhabit-bench-primitives PRIVATE INHABIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
inhabit_target_defaults(inhabit-bench-primitives)

add_executable(inhabit-bench-locomotion locomotion_bench.cpp)
target_link_libraries(inhabit-bench-locomotion PRIVATE inhabit_motion CLI11::CLI11 fmt::fmt)
target_compile_definitions(inhabit-bench-locomotion PRIVATE INHABIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
inhabit_target_defaults(inhabit-bench-locomotion)
