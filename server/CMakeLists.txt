# server/: the service's parts (scene registry, request validation; the inhabitd daemon joins
# them with the request queue, workers and DDS I/O) and the demo main job.
inhabit_library(inhabit_server
  SOURCES
    src/scene_registry.cpp
    src/validate.cpp
  DEPS inhabit_geometry inhabit_motion inhabit_idl Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

add_executable(inhabit-demo src/demo_main.cpp)
target_link_libraries(inhabit-demo PRIVATE inhabit_geometry inhabit_motion CLI11::CLI11 fmt::fmt)
inhabit_target_defaults(inhabit-demo)
target_compile_definitions(inhabit-demo PRIVATE INHABIT_SOURCE_DATA_DIR="${INHABIT_SOURCE_DATA_DIR}"
  INHABIT_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
