cmake_minimum_required(VERSION 3.25)
project(quell VERSION 0.1.0 DESCRIPTION "Filtered B-spline servo-error compensation" LANGUAGES CXX)

option(QUELL_BUILD_SERVER "Build the quell program (CLI, codec, later the service)" ON)
option(QUELL_BUILD_TESTS "Build the GoogleTest suites" ${PROJECT_IS_TOP_LEVEL})
option(QUELL_BUILD_BENCH "Build the benchmarks in tests/bench" ${PROJECT_IS_TOP_LEVEL})
option(QUELL_BUILD_EXAMPLES "Build the example DDS controller (server/examples; the DDS tests need it)" ON)
option(QUELL_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang; sanitizer build)" OFF)
option(QUELL_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(QUELL_STATIC_CLI "Link the quell program statically (static-pie): a third less start-up work" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings live on an interface target so that consumers of quell::core do not inherit them.
add_library(quell_warnings INTERFACE)
# GCC flags designated initializers that omit defaulted members; those are the style we want.
target_compile_options(quell_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                -Wno-missing-field-initializers)
if(QUELL_WARNINGS_AS_ERRORS)
  target_compile_options(quell_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(core)
if(QUELL_BUILD_SERVER)
  add_subdirectory(server)
endif()
if(QUELL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QUELL_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()
