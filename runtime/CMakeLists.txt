# tactus::runtime wires haptics, render, drivers and sim together: the real-time thread, the loops,
# statistics and reports. The `tactus` executable is the CLI over it.
tactus_add_library(NAME runtime SOURCES
  src/rt_thread.cpp
  src/periodic_thread.cpp
  src/session.cpp
  src/devices.cpp
  src/report.cpp
  src/signals.cpp
  src/latency.cpp)
target_link_libraries(tactus_runtime PUBLIC tactus::core tactus::haptics tactus::render tactus::drivers tactus::sim
                                              nlohmann_json::nlohmann_json)

add_executable(tactus
  src/main.cpp
  src/cli_common.cpp
  src/cmd_run.cpp
  src/cmd_latency.cpp
  src/cmd_replay.cpp
  src/cmd_bench_haptics.cpp
  src/cmd_render.cpp
  src/cmd_bench_render.cpp
  src/cmd_bottleneck.cpp
  src/cmd_devices.cpp
  src/cmd_hid.cpp)
target_link_libraries(tactus PRIVATE tactus::runtime CLI11::CLI11 nlohmann_json::nlohmann_json)
tactus_set_warnings(tactus)
install(TARGETS tactus RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
