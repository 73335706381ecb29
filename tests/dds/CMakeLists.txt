# DDS (contract C6) end to end: a real `quell serve --dds-domain N` process, real Fast DDS over
# the loopback-only profile of proto/quell_qos.xml, each test on its own domain id; the
# controller side is this test process (quell::dds::Controller) or the quell-controller program.
add_executable(quell_dds_tests
  dds_support.cpp
  request_test.cpp
  stream_test.cpp
  strand_pool_test.cpp
  errors_test.cpp
  contract_test.cpp
  shutdown_test.cpp
  content_filter_test.cpp
  security_test.cpp)
# strand_pool_test reaches the front end's internal StrandPool.
target_include_directories(quell_dds_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/dds/src)
target_link_libraries(quell_dds_tests PRIVATE quell::dds quell_test_server
  GTest::gmock GTest::gtest_main quell_warnings)
target_compile_definitions(quell_dds_tests PRIVATE
  QUELL_CONTROLLER_PATH="$<TARGET_FILE:quell-controller>"
  QUELL_QOS_FILE="${PROJECT_SOURCE_DIR}/proto/quell_qos.xml"
  QUELL_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/tests/reference")
add_dependencies(quell_dds_tests quell quell-controller)
gtest_discover_tests(quell_dds_tests TEST_PREFIX "dds." DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 120 LABELS dds)

# Online learning over DDS: the service's fits must finish while the stream runs, so these run
# alone (RUN_SERIAL): beside another test's solver they failed about one run in four.
add_executable(quell_dds_learning_tests dds_support.cpp stream_learning_test.cpp)
target_link_libraries(quell_dds_learning_tests PRIVATE quell::dds quell_test_server
  GTest::gmock GTest::gtest_main quell_warnings)
target_compile_definitions(quell_dds_learning_tests PRIVATE
  QUELL_CONTROLLER_PATH="$<TARGET_FILE:quell-controller>"
  QUELL_QOS_FILE="${PROJECT_SOURCE_DIR}/proto/quell_qos.xml"
  QUELL_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/tests/reference")
add_dependencies(quell_dds_learning_tests quell quell-controller)
gtest_discover_tests(quell_dds_learning_tests TEST_PREFIX "dds." DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 300 LABELS dds RUN_SERIAL TRUE)
