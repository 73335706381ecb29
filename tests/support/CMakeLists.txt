# Helpers shared by the test suites that run programs as child processes.
add_library(quell_test_support STATIC run_program.cpp spawn_child.cpp)
target_include_directories(quell_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quell_test_support PUBLIC GTest::gtest PRIVATE quell_warnings)

# A throwaway PostgreSQL cluster per test process (postgres_cluster.hpp), for the store tests.
if(QUELL_BUILD_SERVER)
  find_package(PostgreSQL REQUIRED)
  add_library(quell_test_postgres STATIC postgres_cluster.cpp)
  target_include_directories(quell_test_postgres PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(quell_test_postgres PUBLIC quell_test_support PostgreSQL::PostgreSQL
    PRIVATE quell_warnings)
endif()
