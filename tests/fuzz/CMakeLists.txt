# Fuzzing of the JSON job / plant parsers, the FRF CSV reader and the double formatter
# (server/codec).
# - quell_fuzz_replay_<name>: the fuzz target with a plain main that runs it once on the seed
#   corpus and on every kept regression input (every build, also the sanitizer one).
# - fuzz_<name> + test fuzz.<name>: with QUELL_BUILD_FUZZERS (the clang sanitizer build, preset
#   debug-asan), the target linked with libFuzzer and fuzzed for QUELL_FUZZ_SECONDS (run.sh),
#   label libfuzzer.
set(QUELL_FUZZ_SECONDS 20 CACHE STRING "Seconds each libFuzzer target runs in ctest")
set(QUELL_FUZZ_TARGETS job plant frf_csv shortest_double measurement)

foreach(name ${QUELL_FUZZ_TARGETS})
  add_executable(quell_fuzz_replay_${name} fuzz_${name}.cpp replay_main.cpp)
  target_link_libraries(quell_fuzz_replay_${name} PRIVATE quell::codec quell_warnings)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME fuzz.replay.${name} COMMAND quell_fuzz_replay_${name} ${inputs})
  set_tests_properties(fuzz.replay.${name} PROPERTIES LABELS codec TIMEOUT 120)
endforeach()

if(NOT QUELL_BUILD_FUZZERS)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "QUELL_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
# Coverage feedback from the codec, the code under test (not from core's numerics, which
# would only slow down the unit tests of this build).
target_compile_options(quell_codec PRIVATE -fsanitize=fuzzer-no-link)
foreach(name ${QUELL_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE quell::codec quell_warnings)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:fuzz_${name}> ${name}
                   ${QUELL_FUZZ_SECONDS} ${CMAKE_CURRENT_BINARY_DIR}/work/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS libfuzzer TIMEOUT 300)
endforeach()
