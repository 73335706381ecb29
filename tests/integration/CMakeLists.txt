# Integration tests of `quell serve`: the real program on a loopback port with a temp data
# directory, talked to over real sockets (quell::http_client). Each test starts its own server.
add_executable(quell_integration_tests
  server_process.cpp
  json_schema.cpp
  api_test.cpp
  errors_test.cpp
  durability_test.cpp
  queue_test.cpp
  security_test.cpp
  schema_test.cpp
  plants_identify_test.cpp)
target_link_libraries(quell_integration_tests PRIVATE quell::http_client
  nlohmann_json::nlohmann_json GTest::gmock GTest::gtest_main quell_warnings)
target_compile_definitions(quell_integration_tests PRIVATE
  QUELL_CLI_PATH="$<TARGET_FILE:quell>"
  QUELL_SERVER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../server/data"
  QUELL_INTEGRATION_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  QUELL_TEST_DATA_DIR="${QUELL_TEST_DATA_DIR}"
  QUELL_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/proto/schemas")
add_dependencies(quell_integration_tests quell)
gtest_discover_tests(quell_integration_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
