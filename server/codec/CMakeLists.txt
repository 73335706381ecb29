# JSON <-> core types for C1 (plant model), C2 (job), C3 (result); shared by CLI, REST and DDS.
add_library(quell_codec
  src/frf_codec.cpp src/frf_csv.cpp
  src/json_node.cpp
  src/parse_json.cpp
  src/plant_codec.cpp
  src/job_sections.cpp
  src/job_codec.cpp
  src/coupled_codec.cpp src/mimo_codec.cpp
  src/measurement_codec.cpp
  src/measurement_csv.cpp
  src/result_codec.cpp
  src/shortest_double.cpp
  src/stream_codec.cpp
  src/machine_codec.cpp
  src/toolpath_codec.cpp
  src/result_gcode.cpp)
add_library(quell::codec ALIAS quell_codec)
target_include_directories(quell_codec
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(quell_codec PUBLIC cxx_std_20)
target_link_libraries(quell_codec
  PUBLIC quell::core nlohmann_json::nlohmann_json
  PRIVATE quell_warnings)
