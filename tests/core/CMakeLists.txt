add_executable(quell_core_tests
  identify_test.cpp
  identify_fbs_test.cpp
  identify_mimo_test.cpp
  bspline_test.cpp
  plant_test.cpp
  filter_test.cpp
  least_squares_test.cpp
  compensate_test.cpp
  metrics_test.cpp
  qp_test.cpp
  lookahead_test.cpp
  streaming_test.cpp
  stream_update_test.cpp
  online_learning_test.cpp
  baselines_test.cpp
  compare_test.cpp
  window_limits_test.cpp
  limits_test.cpp
  learning_test.cpp
  structured_normal_test.cpp
  objective_inf_test.cpp
  travel_limits_test.cpp
  spline_search_test.cpp

  coupled_test.cpp
  coupled_limited_test.cpp)
target_link_libraries(quell_core_tests PRIVATE quell::core nlohmann_json::nlohmann_json GTest::gtest_main
                                               quell_warnings)
# ../../core/src: white-box tests of internal pieces (window_limits_test.cpp).
target_include_directories(quell_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..
                                                    ${PROJECT_SOURCE_DIR}/core/src)
target_compile_definitions(quell_core_tests PRIVATE
  QUELL_TEST_DATA_DIR="${QUELL_TEST_DATA_DIR}"
  QUELL_REFERENCE_DIR="${QUELL_REFERENCE_DIR}"
  QUELL_SHARED_DIR="${QUELL_SHARED_DIR}")
gtest_discover_tests(quell_core_tests DISCOVERY_TIMEOUT 30)

# Its own program: it replaces malloc for the whole process to count allocations.
add_executable(quell_core_allocation_tests allocation_test.cpp)
target_link_libraries(quell_core_allocation_tests PRIVATE quell::core GTest::gtest_main
                                                          quell_warnings)
target_include_directories(quell_core_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
gtest_discover_tests(quell_core_allocation_tests DISCOVERY_TIMEOUT 30)

# Toolpaths from CAM (issue 17): the G-code reader and the path planner, their own program.
add_executable(quell_toolpath_tests gcode_reader_test.cpp path_planner_test.cpp
                                    gcode_writer_test.cpp)
target_link_libraries(quell_toolpath_tests PRIVATE quell::core GTest::gtest_main quell_warnings)
target_include_directories(quell_toolpath_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(quell_toolpath_tests PRIVATE QUELL_TEST_DATA_DIR="${QUELL_TEST_DATA_DIR}")
gtest_discover_tests(quell_toolpath_tests DISCOVERY_TIMEOUT 30)

# Independent check of the planned trajectory (issue 17): a node script runs `quell compensate`
# on the slicer disc and a hand-made program (corners, arcs, a helix) and checks the plan from
# the G-code's own geometry: end points, arcs, per-axis limits, time-optimal bound.
find_program(QUELL_NODE_FOR_TOOLPATH node)
if(TARGET quell AND QUELL_NODE_FOR_TOOLPATH)
  add_test(NAME toolpath.independent_check
           COMMAND ${QUELL_NODE_FOR_TOOLPATH} ${CMAKE_CURRENT_SOURCE_DIR}/toolpath_check.mjs
                   $<TARGET_FILE:quell> --all
                   ${PROJECT_SOURCE_DIR}/tests/data/toolpath/seed_printer_machine.json
                   ${PROJECT_SOURCE_DIR}/tests/data/slicer/disc.gcode
                   ${PROJECT_SOURCE_DIR}/tests/data/toolpath/corner_arc_helix.gcode)
  set_tests_properties(toolpath.independent_check PROPERTIES TIMEOUT 300)
elseif(NOT QUELL_NODE_FOR_TOOLPATH)
  message(WARNING "tests/core: node not found (scripts/packages.txt lists nodejs); toolpath.independent_check skipped")
endif()
