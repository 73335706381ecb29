# The quell program (contract C4). Built into ${CMAKE_BINARY_DIR}/bin/quell.
add_executable(quell
  identify_command.cpp
  main.cpp
  run.cpp
  arguments.cpp
  compensate_command.cpp
  summary.cpp
  serve_options.cpp
  serve_command.cpp)
include(GNUInstallDirs)
# Where `quell serve` looks for the dashboard and the seed data when not told: the source tree
# first (developer runs), then the installed data directory.
target_compile_definitions(quell PRIVATE QUELL_VERSION="${PROJECT_VERSION}"
  QUELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUELL_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/quell")
target_link_libraries(quell PRIVATE quell::codec quell::service quell::http quell::dds
  quell_warnings)
set_target_properties(quell PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS quell RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
