// tactus: one executable, one subcommand per job. Exit 0 on success; otherwise one clear line on
// stderr and a non-zero status.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>

#include "cli_common.hpp"
#include "commands.hpp"
#include "tactus/runtime/signals.hpp"

int main(int argc, char** argv) {
  // First thing: a Ctrl-C from now on ends a session cleanly instead of killing the process.
  (void)tactus::runtime::install_stop_signals();
  CLI::App app{"Tactus: dual-rate haptic + graphics VR runtime"};
  app.option_defaults()->always_capture_default();  // --help shows every default
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", "tactus 0.1.0");
  int exit_code = 0;

  tactus::cli::add_run_command(app, exit_code);
  tactus::cli::add_latency_command(app, exit_code);
  tactus::cli::add_replay_command(app, exit_code);
  tactus::cli::add_render_command(app, exit_code);
  tactus::cli::add_bottleneck_command(app, exit_code);
  tactus::cli::add_devices_command(app, exit_code);
  tactus::cli::add_hid_command(app, exit_code);
  tactus::cli::add_check_device_command(app, exit_code);
  tactus::cli::add_scene_command(app, exit_code);
  auto* bench = app.add_subcommand("bench", "Speed-against-error tables");
  bench->require_subcommand(1);
  tactus::cli::add_bench_haptics_command(*bench, exit_code);
  tactus::cli::add_bench_render_command(*bench, exit_code);
  tactus::cli::add_bench_physics_command(*bench, exit_code);

  tactus::cli::refuse_nonfinite_numbers(app);

  try {
    if (argc == 1) {
      app.parse(std::string("run"), false);  // no arguments: the built-in demo, simulated devices
    } else {
      app.parse(argc, argv);
    }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line: which command, and what is wrong with its arguments.
    std::cerr << "tactus: " << e.what() << " (see tactus --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tactus: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
