# bench_hid: decoding costs (5DT report to pose, generic-glove report to pose, descriptor parsing),
# with heap allocations per iteration counted.
add_executable(bench_hid bench_hid.cpp ${PROJECT_SOURCE_DIR}/tests/support/alloc_counter.cpp)
target_include_directories(bench_hid PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(bench_hid PRIVATE tactus::drivers benchmark::benchmark)
tactus_set_warnings(bench_hid)
