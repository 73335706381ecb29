# One store test suite, two backends (the files under --data and PostgreSQL), plus quell serve
# with --store postgresql://. Each test process starts its own PostgreSQL cluster on a free
# loopback port in its own temp directory (tests/support/postgres_cluster.hpp), so the tests
# run in parallel without a lock.
add_executable(quell_store_tests
  store_contract_test.cpp
  postgres_store_test.cpp
  postgres_serve_test.cpp
  replica_test.cpp)
find_package(PostgreSQL REQUIRED)  # the replica test reads the queue's counters itself
target_link_libraries(quell_store_tests PRIVATE quell::store quell_test_postgres quell_test_server
  PostgreSQL::PostgreSQL GTest::gmock GTest::gtest_main quell_warnings)
gtest_discover_tests(quell_store_tests DISCOVERY_TIMEOUT 30 TEST_PREFIX store.
                     PROPERTIES TIMEOUT 180)
