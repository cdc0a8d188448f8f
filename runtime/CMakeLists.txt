# tactus::runtime wires haptics, render, drivers and sim together: the real-time thread, the loops,
# statistics and reports. The `tactus` executable is the CLI over it.
tactus_add_library(NAME runtime SOURCES
  src/rt_thread.cpp
  src/periodic_thread.cpp
  src/session.cpp
  src/haptic_pipeline.cpp
  src/body_coupling.cpp
  src/grasp.cpp
  src/render_loop.cpp
  src/frame_pacer.cpp
  src/adaptive_resolution.cpp
  src/hud.cpp
  src/devices.cpp
  src/check_device.cpp
  src/report.cpp
  src/signals.cpp
  src/latency/environment.cpp
  src/latency/delay_estimate.cpp
  src/latency/cyclictest.cpp
  src/latency/exporters.cpp)
target_link_libraries(tactus_runtime PUBLIC tactus::core tactus::haptics tactus::physics tactus::render tactus::drivers tactus::sim
                                              nlohmann_json::nlohmann_json)

add_subdirectory(cli)
add_subdirectory(app)  # tactus::app, the application stage as an API
