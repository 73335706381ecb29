# Helpers shared by the test suites that run programs as child processes.
add_library(quell_test_support STATIC run_program.cpp spawn_child.cpp)
target_include_directories(quell_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quell_test_support PUBLIC GTest::gtest PRIVATE quell_warnings)
