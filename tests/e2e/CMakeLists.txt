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

# One browser test: node's runner on FILE.test.mjs against the real `quell serve`. One browser
# and a solver on a 2-core machine: RUN_SERIAL keeps other tests off the cores meanwhile.
function(quell_browser_test name file timeout)
  add_test(NAME e2e.${name}
           COMMAND ${QUELL_NODE_EXECUTABLE} --test --test-reporter=spec
                   ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  set_tests_properties(e2e.${name} PROPERTIES
    TIMEOUT ${timeout}
    FIXTURES_REQUIRED quell_web
    RUN_SERIAL TRUE
    ENVIRONMENT "QUELL_BIN=$<TARGET_FILE:quell>;QUELL_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;QUELL_CHROMIUM=${QUELL_CHROMIUM};QUELL_ARTIFACTS=${PROJECT_SOURCE_DIR}/tests/artifacts")
endfunction()

quell_browser_test(dashboard dashboard.test.mjs 150)
# Issue 16, "learn from the machine": measurements on the job page, the Learning view, and a
# three-iteration loop driven through the dashboard.
quell_browser_test(learning learning.test.mjs 180)
# Issue 17, toolpaths: a slicer's G-code through the New job form, the job page's layers, feed
# and G-code download, and a refusal with its line.
quell_browser_test(toolpath toolpath.test.mjs 150)
# Issue 18, access: the dashboard when reads need a token.
quell_browser_test(access access.test.mjs 120)
# Issue 21, coupled axes: the H-frame example through the New job form, the coupled panel
# (joint against per-axis FBS, the cross-coupling matrix) against the C3 result.
quell_browser_test(coupled coupled.test.mjs 120)
