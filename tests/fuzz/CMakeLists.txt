# Fuzzing of the JSON job / plant parsers and the FRF CSV reader (server/codec).
# - quell_fuzz_replay_<name>: the fuzz target built by this (gcc) build with a plain main that
#   runs it once on the seed corpus and on every kept regression input (also under debug-asan).
# - fuzz.build + fuzz.<name>: a separate clang build with libFuzzer, ASan and UBSan (build.sh,
#   into <build>/fuzz), then each target fuzzed for QUELL_FUZZ_SECONDS (run.sh); label
#   libfuzzer (the debug-asan preset leaves these out: they are sanitized already).
set(QUELL_FUZZ_SECONDS 20 CACHE STRING "Seconds each libFuzzer target runs in ctest")
set(QUELL_FUZZ_TARGETS job plant frf_csv)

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

find_program(QUELL_CLANGXX clang++-14)
if(NOT QUELL_CLANGXX)
  message(WARNING "tests/fuzz: clang++-14 not found (scripts/packages.txt lists clang-14); libFuzzer runs skipped")
  return()
endif()
set(fuzz_dir ${CMAKE_BINARY_DIR}/fuzz)
add_test(NAME fuzz.build COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build.sh ${fuzz_dir}/build)
set_tests_properties(fuzz.build PROPERTIES FIXTURES_SETUP quell_fuzz LABELS libfuzzer TIMEOUT 1200)
foreach(name ${QUELL_FUZZ_TARGETS})
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${fuzz_dir}/build/fuzz_${name} ${name}
                   ${QUELL_FUZZ_SECONDS} ${fuzz_dir}/work/${name})
  set_tests_properties(fuzz.${name} PROPERTIES FIXTURES_REQUIRED quell_fuzz LABELS libfuzzer
                       TIMEOUT 300)
endforeach()
