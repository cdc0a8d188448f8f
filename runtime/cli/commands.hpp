// Each subcommand of the `tactus` executable lives in its own cmd_*.cpp and registers itself on the
// CLI11 app through one of these functions. A command's callback stores its exit status in
// `exit_code`; on error it prints exactly one line "tactus <cmd>: <what is wrong>" to stderr and
// sets a non-zero status.
#pragma once

#include <string>

namespace CLI {
class App;
}
namespace tactus::runtime {
struct DeviceChoice;
}

namespace tactus::cli {

void add_run_command(CLI::App& app, int& exit_code);              // cmd_run.cpp
void add_latency_command(CLI::App& app, int& exit_code);          // cmd_latency.cpp
void add_replay_command(CLI::App& app, int& exit_code);           // cmd_replay.cpp      (haptics)
void add_bench_haptics_command(CLI::App& bench, int& exit_code);  // cmd_bench_haptics.cpp
void add_render_command(CLI::App& app, int& exit_code);           // cmd_render.cpp      (render)
void add_bench_render_command(CLI::App& bench, int& exit_code);   // cmd_bench_render.cpp
void add_bench_physics_command(CLI::App& bench, int& exit_code);  // cmd_bench_physics.cpp
void add_bottleneck_command(CLI::App& app, int& exit_code);       // cmd_bottleneck.cpp
void add_devices_command(CLI::App& app, int& exit_code);          // cmd_devices.cpp     (drivers)
void add_hid_command(CLI::App& app, int& exit_code);              // cmd_hid.cpp
void add_check_device_command(CLI::App& app, int& exit_code);     // cmd_check_device.cpp
void add_scene_command(CLI::App& app, int& exit_code);            // cmd_scene.cpp       (scene check)

/// `--skip-device-check` on a command that drives real devices (run, latency); cmd_check_device.cpp.
void add_skip_device_check_flag(CLI::App& sub, bool& skip);
/// Why a command must not drive the real devices of `choice` (their last check failed), or empty;
/// `warning` gets what to say, once the devices are open, about a device never checked.
/// cmd_check_device.cpp.
[[nodiscard]] std::string device_check_refusal(const runtime::DeviceChoice& choice, std::string& warning);

}  // namespace tactus::cli
