cmake_minimum_required(VERSION 3.25)
project(inhabit VERSION 0.1.0 DESCRIPTION "Virtual humans in 3D indoor scenes, served over DDS" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INHABIT_WERROR "Treat warnings as errors (CI)" OFF)
option(INHABIT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(INHABIT_BUILD_TESTS "Build the test suite" ON)
option(INHABIT_BUILD_BENCH "Build the benchmarks" ON)
option(INHABIT_FUZZ "Build the fuzz targets with libFuzzer (clang; the fuzz preset)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(InhabitOptions)
include(InhabitDependencies)

# Where the project's own data (bundled scenes, trained models) lives, for tools and tests.
set(INHABIT_SOURCE_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(INHABIT_SOURCE_MODELS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/models)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

if(INHABIT_BUILD_TESTS)
  enable_testing() # before the parts: viewer/ registers tests of its own
endif()

add_subdirectory(idl)
add_subdirectory(geometry)
add_subdirectory(motion)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(viewer)

if(INHABIT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(INHABIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
