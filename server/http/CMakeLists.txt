# The HTTP/1.1 front of the service (Boost.Beast). Beast is expensive to compile (~30 s and
# ~1.4 GB per translation unit), so it stays in the two files of src/ and out of the header.
find_package(Boost 1.74 REQUIRED)
add_library(quell_http
  src/server.cpp
  src/http_session.cpp)
add_library(quell::http ALIAS quell_http)
target_include_directories(quell_http
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(quell_http PUBLIC cxx_std_20)
# HTTPS (--tls-cert, --tls-key): Beast's ssl_stream over OpenSSL.
find_package(OpenSSL REQUIRED COMPONENTS SSL)
target_link_libraries(quell_http PUBLIC quell::service
  PRIVATE Boost::headers OpenSSL::SSL OpenSSL::Crypto quell_warnings)
