# The server side: JSON codec (contracts C1-C3), storage, the REST service and its HTTP layer,
# the DDS front end (C6), the quell program (C4) and the example DDS controller.
find_package(nlohmann_json 3.11 REQUIRED)

add_subdirectory(codec)
add_subdirectory(store)
add_subdirectory(service)
add_subdirectory(http)
add_subdirectory(client)
add_subdirectory(dds)
add_subdirectory(cli)
if(QUELL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# The example DDS controller (server/examples) is installed beside quell (docker/compose.yaml runs it).
if(TARGET quell-controller)
  include(GNUInstallDirs)
  install(TARGETS quell-controller RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
