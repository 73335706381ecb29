# Browser tests of the dashboard (web/): headless Chromium (Debian's chromium package) driven
# by playwright-core (web/package-lock.json, installed by scripts/web-setup.sh), against the
# real `quell serve` on a loopback port. Screenshots and the downloaded CSV go to tests/artifacts/.
find_program(QUELL_NODE_EXECUTABLE node)
set(QUELL_CHROMIUM /usr/lib/chromium/chromium CACHE FILEPATH "Chromium for the dashboard tests")

if(NOT TARGET quell)
  message(STATUS "tests/e2e: no quell program in this build; dashboard browser tests skipped")
  return()
endif()
if(NOT QUELL_NODE_EXECUTABLE)
  message(WARNING "tests/e2e: node not found (scripts/packages.txt lists nodejs); dashboard browser tests skipped")
  return()
endif()

# npm ci in web/ and the uPlot copy into web/vendor/ (idempotent; meant to run from scripts/setup.sh too).
add_test(NAME e2e.web_setup COMMAND ${PROJECT_SOURCE_DIR}/scripts/web-setup.sh)
set_tests_properties(e2e.web_setup PROPERTIES FIXTURES_SETUP quell_web TIMEOUT 300)

add_test(NAME e2e.dashboard
         COMMAND ${QUELL_NODE_EXECUTABLE} --test --test-reporter=spec
                 ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.test.mjs)
set_tests_properties(e2e.dashboard PROPERTIES
  TIMEOUT 150
  FIXTURES_REQUIRED quell_web
  # One browser and a solver on a 2-core machine: keep other tests off the cores meanwhile.
  RUN_SERIAL TRUE
  ENVIRONMENT "QUELL_BIN=$<TARGET_FILE:quell>;QUELL_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;QUELL_CHROMIUM=${QUELL_CHROMIUM};QUELL_ARTIFACTS=${PROJECT_SOURCE_DIR}/tests/artifacts")

# Issue 16, "learn from the machine": measurements on the job page, the Learning view, and a
# three-iteration loop driven through the dashboard (tests/e2e/learning.test.mjs).
add_test(NAME e2e.learning
         COMMAND ${QUELL_NODE_EXECUTABLE} --test --test-reporter=spec
                 ${CMAKE_CURRENT_SOURCE_DIR}/learning.test.mjs)
set_tests_properties(e2e.learning PROPERTIES
  TIMEOUT 180
  FIXTURES_REQUIRED quell_web
  RUN_SERIAL TRUE
  ENVIRONMENT "QUELL_BIN=$<TARGET_FILE:quell>;QUELL_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;QUELL_CHROMIUM=${QUELL_CHROMIUM};QUELL_ARTIFACTS=${PROJECT_SOURCE_DIR}/tests/artifacts")

# Issue 17, toolpaths: a slicer's G-code through the New job form, the job page's layers, feed
# and G-code download, and a refusal with its line (tests/e2e/toolpath.test.mjs).
add_test(NAME e2e.toolpath
         COMMAND ${QUELL_NODE_EXECUTABLE} --test --test-reporter=spec
                 ${CMAKE_CURRENT_SOURCE_DIR}/toolpath.test.mjs)
set_tests_properties(e2e.toolpath PROPERTIES
  TIMEOUT 150
  FIXTURES_REQUIRED quell_web
  RUN_SERIAL TRUE
  ENVIRONMENT "QUELL_BIN=$<TARGET_FILE:quell>;QUELL_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;QUELL_CHROMIUM=${QUELL_CHROMIUM};QUELL_ARTIFACTS=${PROJECT_SOURCE_DIR}/tests/artifacts")

# Issue 18, access: the dashboard when reads need a token (tests/e2e/access.test.mjs).
add_test(NAME e2e.access
         COMMAND ${QUELL_NODE_EXECUTABLE} --test --test-reporter=spec
                 ${CMAKE_CURRENT_SOURCE_DIR}/access.test.mjs)
set_tests_properties(e2e.access PROPERTIES
  TIMEOUT 120
  FIXTURES_REQUIRED quell_web
  RUN_SERIAL TRUE
  ENVIRONMENT "QUELL_BIN=$<TARGET_FILE:quell>;QUELL_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;QUELL_CHROMIUM=${QUELL_CHROMIUM};QUELL_ARTIFACTS=${PROJECT_SOURCE_DIR}/tests/artifacts")
