add_executable(bench_core triple_buffer_bench.cpp)
target_link_libraries(bench_core PRIVATE tactus::core benchmark::benchmark Threads::Threads)
tactus_set_warnings(bench_core)
