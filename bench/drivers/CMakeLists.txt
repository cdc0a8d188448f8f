# Codec and kinematics costs of the drivers (Google Benchmark), with an allocation counter.
add_executable(tactus_bench_drivers bench_drivers.cpp ${PROJECT_SOURCE_DIR}/tests/support/alloc_counter.cpp)
target_include_directories(tactus_bench_drivers PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(tactus_bench_drivers PRIVATE tactus::drivers tactus::sim benchmark::benchmark)
tactus_set_warnings(tactus_bench_drivers)
