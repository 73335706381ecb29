# Integration tests of `quell serve`: the real program on a loopback port with a temp data
# directory, talked to over real sockets (quell::http_client). Each test starts its own server.

# ServerProcess (a `quell serve` child per test), shared with the DDS tests.
add_library(quell_test_server STATIC server_process.cpp)
target_include_directories(quell_test_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quell_test_server PUBLIC quell::http_client quell_test_support
  nlohmann_json::nlohmann_json PRIVATE quell_warnings)
target_compile_definitions(quell_test_server PUBLIC
  QUELL_CLI_PATH="$<TARGET_FILE:quell>"
  QUELL_SERVER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../server/data"
  QUELL_INTEGRATION_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  QUELL_TEST_DATA_DIR="${QUELL_TEST_DATA_DIR}"
  QUELL_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/proto/schemas")
add_dependencies(quell_test_server quell)

# A test process that starts a server and then dies of SIGKILL (harness_test.cpp).
add_executable(quell_crashing_parent crashing_parent.cpp)
target_link_libraries(quell_crashing_parent PRIVATE quell_test_server quell_warnings)

add_executable(quell_integration_tests
  json_schema.cpp
  access_test.cpp
  api_test.cpp
  errors_test.cpp
  durability_test.cpp
  queue_test.cpp
  security_test.cpp
  schema_test.cpp
  plants_identify_test.cpp
  learning_api_test.cpp
  harness_test.cpp
  http_details_test.cpp
  storage_test.cpp
  retention_test.cpp
  result_streaming_test.cpp
  tls_test.cpp
  budget_test.cpp
  objective_api_test.cpp
  spline_search_api_test.cpp)
# quell::core: learning_api_test simulates the "true" machine (discretize_zoh, simulate).
target_link_libraries(quell_integration_tests PRIVATE quell_test_server quell::core GTest::gmock
  GTest::gtest_main quell_warnings)
target_compile_definitions(quell_integration_tests PRIVATE
  QUELL_CRASHING_PARENT_PATH="$<TARGET_FILE:quell_crashing_parent>")
add_dependencies(quell_integration_tests quell_crashing_parent)
gtest_discover_tests(quell_integration_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

# A learning series over REST driven by quell-controller's simulated machine (issue 16).
find_program(QUELL_NODE_FOR_TESTS node)
if(TARGET quell-controller AND QUELL_NODE_FOR_TESTS)
  add_test(NAME integration.rest_learning_series
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rest_series_test.sh $<TARGET_FILE:quell>
                   $<TARGET_FILE:quell-controller> ${PROJECT_SOURCE_DIR} ${QUELL_NODE_FOR_TESTS})
  set_tests_properties(integration.rest_learning_series PROPERTIES TIMEOUT 300)
endif()

# Coupled axes over REST (claim 11): the H-frame job against its dense reference.
add_executable(quell_coupled_integration_tests coupled_api_test.cpp mimo_plants_api_test.cpp
  json_schema.cpp)
target_link_libraries(quell_coupled_integration_tests PRIVATE quell_test_server GTest::gmock
  GTest::gtest_main quell_warnings)
gtest_discover_tests(quell_coupled_integration_tests DISCOVERY_TIMEOUT 30
                     TEST_PREFIX integration. PROPERTIES TIMEOUT 120)

# Toolpath jobs over REST (issue 17): G-code in, result.gcode out and re-read.
add_executable(quell_toolpath_integration_tests toolpath_api_test.cpp json_schema.cpp)
target_link_libraries(quell_toolpath_integration_tests PRIVATE quell_test_server quell::core
  GTest::gmock GTest::gtest_main quell_warnings)
gtest_discover_tests(quell_toolpath_integration_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
