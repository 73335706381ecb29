# The libFuzzer build: core and the codec compiled by clang with coverage instrumentation,
# AddressSanitizer and UndefinedBehaviorSanitizer, and one fuzzer per target in tests/fuzz.
# A project of its own (the main build uses gcc); tests/fuzz/build.sh configures it.
cmake_minimum_required(VERSION 3.25)
project(quell_fuzz VERSION 0.1.0 LANGUAGES CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
get_filename_component(QUELL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
# core and the codec link this for the project's gcc warning set; not needed here.
add_library(quell_warnings INTERFACE)

# -O1 and line tables only: fast enough to fuzz, and quicker to compile on 2 cores.
set(QUELL_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(-O1 -gline-tables-only -fsanitize=fuzzer-no-link ${QUELL_SANITIZERS})
add_link_options(${QUELL_SANITIZERS})

add_subdirectory(${QUELL_ROOT}/core core)
add_subdirectory(${QUELL_ROOT}/server/codec codec)

foreach(name job plant frf_csv)
  add_executable(fuzz_${name} ../fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE quell::codec)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
