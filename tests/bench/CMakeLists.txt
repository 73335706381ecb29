# Benchmarks: built with the project (build/release/tests/bench/), run by hand; figures go into
# README.md with the machine they came from.
find_package(benchmark 1.7 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

# Benchmarks that read the seed jobs (tests/data) and reference outputs (tests/reference).
function(quell_bench_reads_test_data target)
  target_link_libraries(${target} PRIVATE quell::core nlohmann_json::nlohmann_json quell_warnings)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${target} PRIVATE
    QUELL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    QUELL_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/tests/reference")
endfunction()
add_executable(quell_bench_core bench_core.cpp)
target_link_libraries(quell_bench_core PRIVATE quell::core benchmark::benchmark quell_warnings)
# The max-error objective and travel limits against the plain 2-norm solve (issue 21).
add_executable(quell_bench_objective bench_objective.cpp)
target_link_libraries(quell_bench_objective PRIVATE benchmark::benchmark)
quell_bench_reads_test_data(quell_bench_objective)
add_executable(quell_bench_stream bench_stream.cpp)
target_link_libraries(quell_bench_stream PRIVATE quell::core benchmark::benchmark quell_warnings)

# Load benchmark of quell serve over loopback (needs the quell program and its HTTP client).
if(TARGET quell AND TARGET quell::http_client)
  add_executable(quell_bench_server bench_server.cpp)
  target_link_libraries(quell_bench_server PRIVATE quell::http_client benchmark::benchmark
                                                   quell_warnings)
  target_compile_definitions(quell_bench_server PRIVATE
    QUELL_CLI_PATH="$<TARGET_FILE:quell>"
    QUELL_SEED_JOB="${PROJECT_SOURCE_DIR}/tests/data/seed_butterfly_job.json")
  add_dependencies(quell_bench_server quell)
endif()

# Plant identification: a 4-mode vector fit on 400 points (issue 7: goal <= 50 ms).
add_executable(quell_bench_identify bench_identify.cpp)
target_link_libraries(quell_bench_identify PRIVATE quell::core benchmark::benchmark quell_warnings)
target_include_directories(quell_bench_identify PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The patent's experiment in simulation (issue 8): Markdown tables on stdout; README
# "Reproducing the patent's experiment". Plain executable (its own timing, child processes).
add_executable(quell_bench_patent bench_patent.cpp patent_methods.cpp patent_scaling.cpp)
quell_bench_reads_test_data(quell_bench_patent)
if(QUELL_BUILD_TESTS)
  # Smoke run: the tables on the real seed jobs, small scaling sizes, every --check assertion.
  add_test(NAME bench_patent_smoke COMMAND quell_bench_patent --quick --check)
  set_tests_properties(bench_patent_smoke PROPERTIES TIMEOUT 600 LABELS bench)
endif()

# Core cost of each segment of a DDS-sized stream (issue 5: segment latency p99 <= 2 ms).
add_executable(quell_bench_stream_segments bench_stream_segments.cpp)
quell_bench_reads_test_data(quell_bench_stream_segments)

# How often the machine stalls a running thread (printed by dds_latency.sh beside its figures).
find_package(Threads REQUIRED)
add_executable(quell_bench_machine_stalls machine_stalls.cpp)
target_link_libraries(quell_bench_machine_stalls PRIVATE Threads::Threads quell_warnings)

# Learning from a measured run (issue 16): model update and learning series on the four
# model-error corners; Markdown table on stdout (tests/bench/README.md).
add_executable(quell_bench_learning learning_table.cpp)
quell_bench_reads_test_data(quell_bench_learning)

# Full look-ahead at any length (issue 20): dense/structured crossover and the 10^4..10^7
# sample scaling table, unconstrained and with binding limits (child processes, peak RSS).
add_executable(quell_bench_full_lookahead full_lookahead_scaling.cpp patent_methods.cpp
                                          patent_scaling.cpp)
quell_bench_reads_test_data(quell_bench_full_lookahead)
target_include_directories(quell_bench_full_lookahead PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# Cancel inside one axis's solve (issue 18): request to return, per long phase (goal <= 0.5 s).
add_executable(quell_bench_cancel cancel_latency.cpp)
quell_bench_reads_test_data(quell_bench_cancel)
target_link_libraries(quell_bench_cancel PRIVATE Threads::Threads)
if(QUELL_BUILD_TESTS)  # every phase comes back cancelled (the timing is the benchmark's)
  add_test(NAME bench_cancel_smoke COMMAND quell_bench_cancel --samples 200001)
endif()

# A large slicer job (issue 17): ~20,000 moves stacked from the slicer disc; read_gcode and
# plan_toolpath timed apart (goal: planning <= 1 s), the whole `quell compensate` job in samples/s.
if(TARGET quell)
  add_executable(quell_bench_toolpath toolpath_plan.cpp)
  quell_bench_reads_test_data(quell_bench_toolpath)
  target_compile_definitions(quell_bench_toolpath PRIVATE QUELL_CLI_PATH="$<TARGET_FILE:quell>")
  add_dependencies(quell_bench_toolpath quell)
endif()

# Chosen B-spline parameters (claim 8): a spline search against the plain solve of the seed job.
add_executable(quell_bench_spline_search bench_spline_search.cpp)
quell_bench_reads_test_data(quell_bench_spline_search)
target_link_libraries(quell_bench_spline_search PRIVATE benchmark::benchmark)
target_include_directories(quell_bench_spline_search PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# Coupled axes (claim 11): the joint solve of an H-frame group vs the plain per-axis solve.
add_executable(quell_bench_coupled bench_coupled.cpp)
quell_bench_reads_test_data(quell_bench_coupled)
target_link_libraries(quell_bench_coupled PRIVATE benchmark::benchmark)

# Store time per job on the file store and on PostgreSQL (issue 19: goal <= 2 ms per job).
if(TARGET quell AND TARGET quell_test_postgres)
  add_executable(quell_bench_store bench_store.cpp)
  target_link_libraries(quell_bench_store PRIVATE quell::store quell_test_postgres
                                                  benchmark::benchmark quell_warnings)
  target_compile_definitions(quell_bench_store PRIVATE
    QUELL_CLI_PATH="$<TARGET_FILE:quell>"
    QUELL_SEED_JOB="${PROJECT_SOURCE_DIR}/tests/data/seed_butterfly_job.json"
    QUELL_TINY_JOB="${PROJECT_SOURCE_DIR}/tests/server/data/tiny_valid_job.json")
  add_dependencies(quell_bench_store quell)
endif()
