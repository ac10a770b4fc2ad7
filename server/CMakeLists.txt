# server/: the service's parts (scene registry, request validation, synthesizer, request queue and
# workers, DDS I/O), the inhabitd daemon and the demo main job.
inhabit_library(inhabit_server
  SOURCES
    src/scene_registry.cpp
    src/validate.cpp
    src/synthesizer.cpp
    src/service.cpp
    src/dds_server.cpp
  DEPS inhabit_geometry inhabit_motion inhabit_dds Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt spdlog::spdlog)

add_executable(inhabitd src/inhabitd_main.cpp)
target_link_libraries(inhabitd PRIVATE inhabit_server CLI11::CLI11 spdlog::spdlog)
inhabit_target_defaults(inhabitd)
target_compile_definitions(inhabitd PRIVATE INHABIT_SOURCE_DATA_DIR="${INHABIT_SOURCE_DATA_DIR}"
  INHABIT_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

add_executable(inhabit-demo src/demo_main.cpp)
target_link_libraries(inhabit-demo PRIVATE inhabit_geometry inhabit_motion inhabit_viewer inhabit_client CLI11::CLI11 fmt::fmt)
add_dependencies(inhabit-demo inhabitd)
inhabit_target_defaults(inhabit-demo)
target_compile_definitions(inhabit-demo PRIVATE INHABIT_SOURCE_DATA_DIR="${INHABIT_SOURCE_DATA_DIR}"
  INHABIT_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
