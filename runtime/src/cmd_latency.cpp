// Interim registration until this command lands.
#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"

namespace tactus::cli {

void add_latency_command(CLI::App& app, int& exit_code) {
  auto* sub = app.add_subcommand("latency", "(not built yet)");
  sub->allow_extras();
  sub->callback([&exit_code] {
    std::cerr << "tactus latency: this command is not built yet\n";
    exit_code = 2;
  });
}

}  // namespace tactus::cli
