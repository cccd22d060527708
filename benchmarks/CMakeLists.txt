add_executable(bench_filters bench_filters.cpp)
target_link_libraries(bench_filters PRIVATE nf::estimation benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_filters)

add_executable(bench_allan bench_allan.cpp)
target_link_libraries(bench_allan PRIVATE nf::estimation benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_allan)

# Not Google Benchmark: coverage of the Allan fit's intervals over simulated noise classes, printed
# as a table (docs/allan.md "Coverage"); its generator is the unit-tested tests/estimation one.
add_executable(bench_allan_coverage bench_allan_coverage.cpp)
target_link_libraries(bench_allan_coverage PRIVATE nf::estimation)
nf_setup_target(bench_allan_coverage)

add_executable(bench_modbus bench_modbus.cpp)
target_link_libraries(bench_modbus PRIVATE nf::hal_modbus_sim benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_modbus)

add_executable(bench_can bench_can.cpp)
target_link_libraries(bench_can PRIVATE nf::hal_can_sim benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_can)

add_executable(bench_database bench_database.cpp)
target_link_libraries(bench_database PRIVATE nf::database benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_database)

# Not Google Benchmark: one long run of the paper campaign, printed as a table.
add_executable(bench_campaign bench_campaign.cpp)
target_link_libraries(bench_campaign PRIVATE nf::bench_devices nf::bench nf::database)
target_compile_definitions(bench_campaign PRIVATE NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
nf_setup_target(bench_campaign)

# Not Google Benchmark: predicted vs achieved sigma over a 960-trial simulated campaign.
add_executable(bench_prediction bench_prediction.cpp)
target_link_libraries(bench_prediction PRIVATE nf::bench_devices nf::bench nf::database)
target_compile_definitions(bench_prediction PRIVATE NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
nf_setup_target(bench_prediction)

add_executable(bench_design bench_design.cpp)
target_link_libraries(bench_design PRIVATE nf::estimation benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_design)

add_executable(bench_dbc bench_dbc.cpp)
target_link_libraries(bench_dbc PRIVATE nf::can_dbc benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_dbc PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
nf_setup_target(bench_dbc)

add_executable(bench_profile bench_profile.cpp)
target_link_libraries(bench_profile PRIVATE nf::hal_can benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_profile PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
nf_setup_target(bench_profile)

# Not Google Benchmark: publishing to the lab store (trials/s, MB/s, with and without raw) and the
# lab report over 10,000 trials, against a real PostgreSQL server (docs/lab-store.md).
add_executable(bench_lab_store bench_lab_store.cpp)
target_link_libraries(bench_lab_store PRIVATE nf::db_pg nf::bench nf::database PkgConfig::PQXX)
target_compile_definitions(bench_lab_store PRIVATE NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
nf_setup_target(bench_lab_store)

# Not Google Benchmark: heading bias and RMS against the lab's timing without a latch, printed as
# the table of docs/bench.md "Timing without a latch".
add_executable(bench_timing bench_timing.cpp)
target_link_libraries(bench_timing PRIVATE nf::bench_devices nf::bench)
nf_setup_target(bench_timing)
