add_executable(bench_filters bench_filters.cpp)
target_link_libraries(bench_filters PRIVATE nf::estimation benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_filters)

add_executable(bench_allan bench_allan.cpp)
target_link_libraries(bench_allan PRIVATE nf::estimation benchmark::benchmark benchmark::benchmark_main)
nf_setup_target(bench_allan)
