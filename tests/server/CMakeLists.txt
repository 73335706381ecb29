# Tests of the server side: the JSON codec (C1-C3) and the quell program (C4).
add_executable(quell_codec_tests
  frf_codec_test.cpp
  parse_json_test.cpp
  plant_codec_test.cpp
  job_codec_test.cpp
  result_codec_test.cpp
  shortest_double_test.cpp
  enums_test.cpp
  measurement_codec_test.cpp
  spline_search_codec_test.cpp

  coupled_codec_test.cpp)
target_link_libraries(quell_codec_tests PRIVATE quell::codec GTest::gmock GTest::gtest_main
                                                quell_warnings)
target_compile_definitions(quell_codec_tests PRIVATE QUELL_TEST_DATA_DIR="${QUELL_TEST_DATA_DIR}")
gtest_discover_tests(quell_codec_tests DISCOVERY_TIMEOUT 30)

# The program is spawned as a process: exit codes and streams are what a user sees.
# progress_bar.cpp is compiled in as well: its rate limit is tested without a program.
add_executable(quell_cli_tests cli_test.cpp identify_cli_test.cpp progress_cli_test.cpp
  ${PROJECT_SOURCE_DIR}/server/cli/progress_bar.cpp)
target_include_directories(quell_cli_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/cli)
target_link_libraries(quell_cli_tests PRIVATE quell_test_support nlohmann_json::nlohmann_json GTest::gmock
                                              GTest::gtest_main quell_warnings)
target_compile_definitions(quell_cli_tests PRIVATE
  QUELL_CLI_PATH="$<TARGET_FILE:quell>"
  QUELL_SERVER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  QUELL_TEST_DATA_DIR="${QUELL_TEST_DATA_DIR}")
add_dependencies(quell_cli_tests quell)
gtest_discover_tests(quell_cli_tests DISCOVERY_TIMEOUT 30)

# The same contract straight from ctest, without any test code between it and the program.
add_test(NAME quell_cli.version COMMAND quell --version)
set_tests_properties(quell_cli.version PROPERTIES PASS_REGULAR_EXPRESSION "^quell [0-9]+\\.[0-9]+")
add_test(NAME quell_cli.invalid_job_names_field
         COMMAND quell compensate ${CMAKE_CURRENT_SOURCE_DIR}/data/invalid_desired_string.json)
set_tests_properties(quell_cli.invalid_job_names_field PROPERTIES
  PASS_REGULAR_EXPRESSION "error: axes\\[0\\]\\.desired\\[17\\]: expected a number")

# The REST service's routing, plots, static files and tenants without sockets.
add_executable(quell_service_tests service_test.cpp access_test.cpp)
target_link_libraries(quell_service_tests PRIVATE quell::service GTest::gmock GTest::gtest_main
                                                  quell_warnings)
target_compile_definitions(quell_service_tests PRIVATE
  QUELL_SERVER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(quell_service_tests DISCOVERY_TIMEOUT 30)
