# The REST service without sockets: routing (C5), job queue and workers, plants, plots,
# metrics, static files. Beast-free on purpose (see ../http for the I/O side).
add_library(quell_service
  src/access.cpp
  src/clock.cpp
  src/frequency_response.cpp
  src/http_message.cpp
  src/job_manager.cpp
  src/job_record.cpp
  src/job_routes.cpp
  src/learning_routes.cpp
  src/log.cpp
  src/measurement_analysis.cpp
  src/measurement_registry.cpp
  src/measurement_routes.cpp
  src/metrics.cpp
  src/plant_registry.cpp
  src/plant_routes.cpp
  src/plot.cpp
  src/plot_svg.cpp
  src/result_csv.cpp
  src/result_routes.cpp
  src/gcode_routes.cpp
  src/route_support.cpp
  src/series_routes.cpp
  src/service.cpp
  src/solver.cpp
  src/static_files.cpp
  src/target.cpp)
add_library(quell::service ALIAS quell_service)
target_include_directories(quell_service
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(quell_service PUBLIC cxx_std_20)
target_compile_definitions(quell_service PRIVATE QUELL_VERSION="${PROJECT_VERSION}")
find_package(Threads REQUIRED)
# SHA-256 of bearer tokens (access.cpp).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(quell_service
  PUBLIC quell::codec quell::store Threads::Threads
  PRIVATE quell_warnings OpenSSL::Crypto)
