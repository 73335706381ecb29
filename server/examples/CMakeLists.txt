# quell-controller: how a machine vendor integrates Quell over DDS (contract C6). Built into
# ${CMAKE_BINARY_DIR}/bin beside quell.
add_executable(quell-controller controller_main.cpp controller_options.cpp simulated_machine.cpp
                                rest_series.cpp)
target_compile_definitions(quell-controller PRIVATE
  QUELL_DEFAULT_JOB="${PROJECT_SOURCE_DIR}/tests/data/seed_butterfly_job.json")
target_link_libraries(quell-controller PRIVATE quell::dds quell::http_client quell_warnings)
set_target_properties(quell-controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
