# Durable storage: the Store interface, the file store under --data (plants, accepted jobs and
# finished results as JSON files).
add_library(quell_store
  src/atomic_file.cpp
  src/file_store.cpp
  src/store.cpp)
add_library(quell::store ALIAS quell_store)
target_include_directories(quell_store PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(quell_store PUBLIC cxx_std_20)
target_link_libraries(quell_store PUBLIC nlohmann_json::nlohmann_json PRIVATE quell_warnings)
