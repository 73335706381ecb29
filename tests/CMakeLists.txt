find_package(GTest 1.12 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
include(GoogleTest)

# Where tests find their data: tests/data (jobs), tests/reference (values from independent scripts).
set(QUELL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(QUELL_REFERENCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/reference)
set(QUELL_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared)

add_subdirectory(support)
add_subdirectory(core)
if(QUELL_BUILD_SERVER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()
# quell serve over real loopback sockets (needs the quell program and its HTTP client).
if(QUELL_BUILD_SERVER AND TARGET quell)
  add_subdirectory(integration)
endif()
# The store's contract against both backends, and quell serve --store postgresql://.
if(QUELL_BUILD_SERVER AND TARGET quell)
  add_subdirectory(store)
endif()
# quell serve --dds-domain over a real loopback-only DDS domain (contract C6).
if(QUELL_BUILD_SERVER AND TARGET quell-controller)
  add_subdirectory(dds)
endif()
# The README and the room guides: named files exist, the REST example runs.
add_subdirectory(docs)
# Packaging (docker/, install rules) and fuzzing of the codec's parsers.
if(QUELL_BUILD_SERVER AND TARGET quell)
  add_subdirectory(packaging)
  add_subdirectory(fuzz)
endif()
