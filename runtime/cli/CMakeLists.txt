# The `tactus` executable: one subcommand per cmd_*.cpp over tactus::runtime and the benchmark engines.
add_executable(tactus
  main.cpp
  cli_common.cpp
  progress.cpp
  cmd_run.cpp
  cmd_latency.cpp
  cmd_replay.cpp
  cmd_bench_haptics.cpp
  cmd_render.cpp
  cmd_bench_render.cpp
  cmd_bench_physics.cpp
  cmd_bottleneck.cpp
  cmd_devices.cpp
  cmd_check_device.cpp
  cmd_hid.cpp
  cmd_scene.cpp)
target_link_libraries(tactus PRIVATE tactus::runtime tactus::bench_haptics tactus::bench_render tactus::bench_physics CLI11::CLI11
                                     nlohmann_json::nlohmann_json)
tactus_set_warnings(tactus)
install(TARGETS tactus RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# build/runtime/tactus, where the README, scripts/demo.sh and the docs run it.
set_target_properties(tactus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/runtime)
