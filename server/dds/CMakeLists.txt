# The DDS front end (contract C6, Fast DDS 2.9): types generated from proto/quell.idl, the
# service side (requests through the job queue, streams through core's streaming compensator,
# plants into the registry) and the controller side used by server/examples and the tests.
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(QUELL_FASTDDSGEN fastddsgen REQUIRED)

set(idl ${PROJECT_SOURCE_DIR}/proto/quell.idl)
set(generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(generated
  ${generated_dir}/quell.h ${generated_dir}/quell.cxx
  ${generated_dir}/quellPubSubTypes.h ${generated_dir}/quellPubSubTypes.cxx
  ${generated_dir}/quellTypeObject.h ${generated_dir}/quellTypeObject.cxx)
# -cs: case-sensitive identifiers; -typeobject: the type objects Fast DDS's SQL content filter
# needs (registered, not announced in discovery: see participant.cpp); -t keeps fastddsgen's temporary file in the build tree
# (in /tmp, parallel builds collide).
add_custom_command(
  OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${generated_dir}/tmp
  COMMAND ${QUELL_FASTDDSGEN} -cs -typeobject -replace -d ${generated_dir} -t ${generated_dir}/tmp ${idl}
  DEPENDS ${idl}
  COMMENT "fastddsgen proto/quell.idl"
  VERBATIM)

# Generated code: built without our warning flags (it is not ours to fix).
add_library(quell_dds_types STATIC ${generated})
target_include_directories(quell_dds_types PUBLIC ${generated_dir})
target_link_libraries(quell_dds_types PUBLIC fastrtps fastcdr)
# C++17 for fastddsgen's output: with -typeobject it instantiates fastcdr 1.0's array
# serializers, whose `uint8_t == Cdr::Endianness` comparisons C++20's rewritten operator
# candidates make ambiguous for clang 14 (the debug-asan build). The code is C++11.
set_target_properties(quell_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_STANDARD 17)

add_library(quell_dds
  src/convert.cpp
  src/front.cpp
  src/match_tracker.cpp
  src/participant.cpp
  src/request_handler.cpp
  src/stream_router.cpp
  src/security.cpp
  src/stream_learning.cpp
  src/stream_session.cpp
  src/strand_pool.cpp
  src/controller.cpp)
add_library(quell::dds ALIAS quell_dds)
target_include_directories(quell_dds
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(quell_dds PUBLIC cxx_std_20)
target_compile_definitions(quell_dds PRIVATE
  QUELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUELL_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/quell")
target_link_libraries(quell_dds
  PUBLIC quell_dds_types quell::codec quell::service nlohmann_json::nlohmann_json
  PRIVATE quell_warnings)
