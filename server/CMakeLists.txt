# server/: the long-running daemon (inhabitd, with the service issue) and the demo main job.
add_executable(inhabit-demo src/demo_main.cpp)
target_link_libraries(inhabit-demo PRIVATE inhabit_geometry inhabit_motion CLI11::CLI11 fmt::fmt)
inhabit_target_defaults(inhabit-demo)
target_compile_definitions(inhabit-demo PRIVATE INHABIT_SOURCE_DATA_DIR="${INHABIT_SOURCE_DATA_DIR}"
  INHABIT_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
