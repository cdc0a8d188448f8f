// Interim registration until this command's owner lands it (see docs/ for the plan).
#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"

namespace tactus::cli {

void add_replay_command(CLI::App& app, int& exit_code) {
  auto* sub = app.add_subcommand("replay", "(not built yet)");
  sub->allow_extras();
  sub->callback([&exit_code] {
    std::cerr << "tactus replay: this command is not built yet\n";
    exit_code = 2;
  });
}

}  // namespace tactus::cli
