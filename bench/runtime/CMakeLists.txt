add_executable(bench_runtime latency_bench.cpp)
target_link_libraries(bench_runtime PRIVATE tactus::runtime benchmark::benchmark)
tactus_set_warnings(bench_runtime)
