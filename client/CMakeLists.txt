# client/: inhabit::Client and the inhabit CLI. Depends on the DDS types only — never on geometry
# or motion — so a game or a pipeline links a small library.
inhabit_library(inhabit_client
  SOURCES src/client.cpp src/recording.cpp
  DEPS inhabit_dds
  PRIVATE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt)

add_executable(inhabit src/cli_main.cpp)
target_link_libraries(inhabit PRIVATE inhabit_client CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
inhabit_target_defaults(inhabit)
