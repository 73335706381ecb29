add_library(quell_core
  src/identify_validate.cpp src/identify_vector_fit.cpp src/identify_refine.cpp src/identify_modal.cpp src/identify_quality.cpp src/identify_h1.cpp
  src/plant.cpp
  src/discretize.cpp
  src/bspline.cpp
  src/filter.cpp
  src/gram.cpp
  src/least_squares.cpp
  src/structured_normal.cpp
  src/limits_ipm.cpp
  src/qp.cpp
  src/limits.cpp
  src/travel_limits.cpp
  src/objective_inf.cpp
  src/band_search.cpp
  src/windowed.cpp
  src/streaming.cpp
  src/online_learning.cpp
  src/metrics.cpp
  src/compensate.cpp
  src/spline_search.cpp
  src/plant_mimo.cpp src/identify_mimo.cpp
  src/coupled_solve.cpp
  src/coupled_windowed.cpp
  src/learning_signals.cpp
  src/learning_refine.cpp
  src/compare.cpp
  src/shapers.cpp
  src/zpetc.cpp
  src/gcode_reader.cpp
  src/gcode_arc.cpp
  src/toolpath_polyline.cpp
  src/path_segments.cpp
  src/path_profile.cpp
  src/path_smoothing.cpp
  src/path_planner.cpp
  src/gcode_writer.cpp)
add_library(quell::core ALIAS quell_core)
target_include_directories(quell_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(quell_core PUBLIC cxx_std_20)
# quell_warnings is build-only: the installed package must not need it.
target_link_libraries(quell_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:quell_warnings>)
set_target_properties(quell_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Installed CMake package: find_package(quell) gives quell::core (headers in include/quell).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(quell_core PROPERTIES EXPORT_NAME core)
install(TARGETS quell_core EXPORT quellTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/quell DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(QUELL_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/quell)
install(EXPORT quellTargets NAMESPACE quell:: DESTINATION ${QUELL_CMAKE_INSTALL_DIR})
configure_package_config_file(quellConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/quellConfig.cmake
                              INSTALL_DESTINATION ${QUELL_CMAKE_INSTALL_DIR})
# 0.x: a new minor version may break the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quellConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quellConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/quellConfigVersion.cmake
        DESTINATION ${QUELL_CMAKE_INSTALL_DIR})
