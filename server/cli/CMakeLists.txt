# The quell program (contract C4). Built into ${CMAKE_BINARY_DIR}/bin/quell. `quell serve` runs
# quell-serve from the same directory (serve_launcher.hpp says why they are two programs).
add_library(quell_cli_arguments STATIC arguments.cpp)
target_link_libraries(quell_cli_arguments PRIVATE quell_warnings)

add_executable(quell
  heap_tuning.cpp
  identify_command.cpp
  main.cpp
  progress_bar.cpp
  run.cpp
  compensate_command.cpp
  summary.cpp
  serve_launcher.cpp)
target_compile_definitions(quell PRIVATE QUELL_VERSION="${PROJECT_VERSION}")
target_link_libraries(quell PRIVATE quell_cli_arguments quell::codec quell_warnings)
# A `quell compensate` run is ~20 ms, and the dynamic loader's relocations and page faults were
# ~2-4 ms of it (callgrind: 1.9 M instructions for `quell --version`, 0.16 M static). quell
# links only core and codec (C++ and glibc), so static-pie costs nothing at run time and keeps
# ASLR. Not with sanitizers (they need the dynamic runtime).
if(QUELL_STATIC_CLI AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -static-pie)
  check_cxx_source_compiles("int main() { return 0; }" QUELL_HAVE_STATIC_PIE)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(QUELL_HAVE_STATIC_PIE)
    target_link_options(quell PRIVATE -static-pie)
  else()
    message(STATUS "quell: the toolchain cannot link static-pie; quell is linked dynamically")
  endif()
endif()

add_executable(quell-serve
  serve_main.cpp
  serve_options.cpp
  serve_command.cpp)
include(GNUInstallDirs)
# Where `quell serve` looks for the dashboard and the seed data when not told: the source tree
# first (developer runs), then the installed data directory.
target_compile_definitions(quell-serve PRIVATE
  QUELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUELL_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/quell")
target_link_libraries(quell-serve PRIVATE quell_cli_arguments quell::codec quell::service
  quell::http quell::dds quell_warnings)
set_target_properties(quell quell-serve PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Whatever builds quell (tests, benchmarks) gets a working `quell serve` too.
add_dependencies(quell quell-serve)
install(TARGETS quell quell-serve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The dashboard and the seed data beside the program: share/quell/{web,seed_*.json}, where
# `quell serve` finds them when it runs from an installed prefix (serve_options.cpp).
# web/vendor/ holds uPlot, copied from npm by scripts/web-setup.sh (scripts/setup.sh runs it).
set(QUELL_WEB_DIR ${PROJECT_SOURCE_DIR}/web)
install(CODE "
  if(NOT EXISTS \"${QUELL_WEB_DIR}/vendor/uPlot.esm.js\")
    message(FATAL_ERROR \"web/vendor/uPlot.esm.js is missing: run scripts/web-setup.sh before installing\")
  endif()")
install(FILES ${QUELL_WEB_DIR}/index.html DESTINATION ${CMAKE_INSTALL_DATADIR}/quell/web)
install(DIRECTORY ${QUELL_WEB_DIR}/css ${QUELL_WEB_DIR}/js ${QUELL_WEB_DIR}/vendor
        DESTINATION ${CMAKE_INSTALL_DATADIR}/quell/web)
install(FILES ${PROJECT_SOURCE_DIR}/tests/integration/data/seed_table1_plants.json
              ${PROJECT_SOURCE_DIR}/tests/data/seed_butterfly_job.json
        DESTINATION ${CMAKE_INSTALL_DATADIR}/quell)
# Contracts (JSON Schemas, OpenAPI) and the DDS QoS profiles, when present.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/proto/ DESTINATION ${CMAKE_INSTALL_DATADIR}/quell
        FILES_MATCHING PATTERN "*.json" PATTERN "*.yaml" PATTERN "*.xml" PATTERN "*.idl")
# Beside its governance.xml (share/quell/security), which it signs.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/proto/security/make_identities.sh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/quell/security)
