# The user's documents (issue 22): every file the guides name exists, and the README's REST
# example runs as printed against a real server.
find_program(QUELL_NODE_FOR_DOCS node)
if(NOT QUELL_NODE_FOR_DOCS)
  message(WARNING "tests/docs: node not found (scripts/packages.txt lists nodejs); docs tests skipped")
  return()
endif()
add_test(NAME docs.readme_paths
         COMMAND ${QUELL_NODE_FOR_DOCS} ${CMAKE_CURRENT_SOURCE_DIR}/readme_paths.mjs ${PROJECT_SOURCE_DIR})
if(TARGET quell)
  add_test(NAME integration.readme_rest_example
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/readme_rest_example.sh $<TARGET_FILE:quell>
                   ${PROJECT_SOURCE_DIR} ${QUELL_NODE_FOR_DOCS})
  set_tests_properties(integration.readme_rest_example PROPERTIES TIMEOUT 120)
endif()
if(TARGET quell)
  add_test(NAME docs.proto_examples
           COMMAND ${QUELL_NODE_FOR_DOCS} ${CMAKE_CURRENT_SOURCE_DIR}/proto_examples.mjs
                   $<TARGET_FILE:quell> ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs.proto_examples PROPERTIES TIMEOUT 120)
endif()
