# Packaging: the Docker files (linted and checked without a docker engine, which these
# machines do not have) and the install rules (a consumer built against the installed package).
set(docker_dir ${PROJECT_SOURCE_DIR}/docker)
set(here ${CMAKE_CURRENT_SOURCE_DIR})
find_program(QUELL_NODE_EXECUTABLE node)
# Not part of the sanitizer run (CMakePresets.json: debug-asan excludes this label).
set_property(DIRECTORY PROPERTY LABELS packaging)

if(QUELL_NODE_EXECUTABLE)
  # dockerfilelint, pinned by docker/package-lock.json.
  add_test(NAME docker.lint_setup COMMAND ${docker_dir}/lint-setup.sh)
  set_tests_properties(docker.lint_setup PROPERTIES FIXTURES_SETUP quell_docker_lint TIMEOUT 300)
  add_test(NAME docker.lint COMMAND ${docker_dir}/node_modules/.bin/dockerfilelint
                                    ${docker_dir}/Dockerfile)
  # The linter does find problems: a Dockerfile with known faults must fail it.
  add_test(NAME docker.lint_finds_faults COMMAND ${docker_dir}/node_modules/.bin/dockerfilelint
                                                 ${here}/data/separate_list.Dockerfile)
  set_tests_properties(docker.lint_finds_faults PROPERTIES WILL_FAIL TRUE)
  add_test(NAME docker.compose COMMAND ${QUELL_NODE_EXECUTABLE} ${here}/check_compose.mjs
                                       ${docker_dir}/compose.yaml ${docker_dir}/node_modules)
  set_tests_properties(docker.lint docker.lint_finds_faults docker.compose PROPERTIES
                       FIXTURES_REQUIRED quell_docker_lint)

  # One package list: the Dockerfile installs scripts/packages.txt through setup.sh.
  add_test(NAME docker.one_package_list
           COMMAND ${QUELL_NODE_EXECUTABLE} ${here}/check_dockerfile.mjs ${docker_dir}/Dockerfile)
  add_test(NAME docker.one_package_list_refuses_own_list
           COMMAND ${QUELL_NODE_EXECUTABLE} ${here}/check_dockerfile.mjs
                   ${here}/data/separate_list.Dockerfile)
  set_tests_properties(docker.one_package_list_refuses_own_list PROPERTIES WILL_FAIL TRUE)
else()
  message(WARNING "tests/packaging: node not found (scripts/packages.txt lists nodejs); Docker checks skipped")
endif()

if(TARGET quell)
  # The runtime image's packages, derived from what the programs load (as the image does).
  add_test(NAME docker.runtime_packages
           COMMAND bash -c "list=$(\"$0\" \"$1\" \"$2\") && echo \"$list\" && grep -qx libstdc++6 <<<\"$list\" && grep -q '^libfastrtps' <<<\"$list\""
                   ${docker_dir}/runtime-packages.sh $<TARGET_FILE:quell> $<TARGET_FILE:quell-serve>)

  # cmake --install into a temp prefix; a consumer of find_package(quell); installed quell serve.
  add_test(NAME packaging.install_consumer
           COMMAND ${here}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install
                   ${here}/consumer -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
                   "-DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
  set_tests_properties(packaging.install_consumer PROPERTIES TIMEOUT 300)
endif()
