find_package(benchmark REQUIRED)
add_executable(percas_bench_io io_bench.cc)
target_link_libraries(percas_bench_io PRIVATE percas benchmark::benchmark)
target_compile_options(percas_bench_io PRIVATE ${PERCAS_WARNINGS})
