# Durable storage: the Store interface, the file store under --data (plants, accepted jobs and
# finished results as JSON files) and the PostgreSQL store (libpq; large bodies deflated).
find_package(PostgreSQL REQUIRED)  # libpq-dev
find_package(ZLIB REQUIRED)        # zlib1g-dev
add_library(quell_store
  src/atomic_file.cpp
  src/compression.cpp
  src/file_store.cpp
  src/pg_connection.cpp
  src/pg_schema.cpp
  src/postgres_queue.cpp
  src/postgres_store.cpp
  src/store.cpp)
add_library(quell::store ALIAS quell_store)
target_include_directories(quell_store PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(quell_store PUBLIC cxx_std_20)
target_link_libraries(quell_store PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PostgreSQL::PostgreSQL ZLIB::ZLIB quell_warnings)
