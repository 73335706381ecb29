# One store test suite, two backends (the files under --data and PostgreSQL), plus quell serve
# with --store postgresql://. Each test process starts its own PostgreSQL cluster on a free
# loopback port in its own temp directory (tests/support/postgres_cluster.hpp), so the tests
# run in parallel without a lock.
add_executable(quell_store_tests
  store_contract_test.cpp
  postgres_store_test.cpp
  postgres_serve_test.cpp)
target_link_libraries(quell_store_tests PRIVATE quell::store quell_test_postgres quell_test_server
  GTest::gmock GTest::gtest_main quell_warnings)
gtest_discover_tests(quell_store_tests DISCOVERY_TIMEOUT 30 TEST_PREFIX store.
                     PROPERTIES TIMEOUT 180)

# Three replicas on one cluster (~75 s of both cores for 300 jobs): alone, so that its leases
# are not starved by other tests.
find_package(PostgreSQL REQUIRED)  # the test reads the queue's counters itself
add_executable(quell_replica_tests replica_test.cpp)
target_link_libraries(quell_replica_tests PRIVATE quell::store quell_test_postgres
  quell_test_server PostgreSQL::PostgreSQL GTest::gmock GTest::gtest_main quell_warnings)
gtest_discover_tests(quell_replica_tests DISCOVERY_TIMEOUT 30 TEST_PREFIX store.
                     PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
